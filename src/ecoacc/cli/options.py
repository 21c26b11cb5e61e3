"""What every command of the CLI shares: the parser class, numeric options with their bounds,
the scenario argument, the output folder and the exit codes.

A command module (``ecoacc.cli.<group>``) declares its subparsers with these helpers
(kebab-case options; :func:`add_scenario_argument`, :func:`add_number_option`); its handler
``_cmd_<name>(args) -> int`` imports what it needs (no heavy import at module level), calls the
library and returns the exit code. It may raise ``ConfigError`` (e.g. from
:func:`parse_number` or :func:`load_scenario_arg`); :func:`ecoacc.cli.app.main` turns it into
the one-line message and exit code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from ecoacc.errors import ConfigError

PROG = "ecoacc"
EXIT_OK = 0  # [-] success
EXIT_USAGE = 2  # [-] bad option, argument or scenario (argparse's convention)
EXIT_BROKEN_PIPE = 141  # [-] 128 + SIGPIPE, as a shell reports ``ecoacc ... | head``
DEFAULT_SCENARIO = "arcadia"
SEED_MAX = 2**31 - 1  # [-] largest seed any command takes


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line (``ecoacc: error: ...``), exit 2."""

    def error(self, message: str) -> NoReturn:
        hint = f" (see '{self.prog} --help')"
        print_error(message + hint)
        raise SystemExit(EXIT_USAGE)


def print_error(message: str) -> None:
    """Print ``ecoacc: error: <message>`` as exactly one line on stderr."""
    one_line = " ".join(str(message).splitlines())
    print(f"{PROG}: error: {one_line}", file=sys.stderr)


def _format_bound(x: float) -> str:
    return f"{x:g}"


def _bounds_text(
    *, ge: float | None, gt: float | None, le: float | None, lt: float | None, integer: bool
) -> str:
    parts = [
        f"{op} {_format_bound(b)}"
        for op, b in ((">=", ge), (">", gt), ("<=", le), ("<", lt))
        if b is not None
    ]
    kind = "an integer" if integer else "a number"
    return " ".join([kind, " and ".join(parts)]) if parts else kind


def parse_number(
    option: str,
    raw: str | float,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    integer: bool = False,
) -> float:
    """Parse the value of a numeric option and check its bounds.

    Parameters
    ----------
    option : str
        The option as the user types it, e.g. ``"--lambda"``; it is the field of the error.
    raw : str or number
        The text given on the command line (or an already parsed number).
    ge, gt, le, lt : float, optional
        Bounds: ``value >= ge``, ``value > gt``, ``value <= le``, ``value < lt``.
    integer : bool
        Require an integer (returned as ``int``).

    Returns
    -------
    float or int
        The value (``int`` if ``integer``).

    Raises
    ------
    ConfigError
        ``--lambda: got -3; allowed: a number >= 0`` for a value that is not a finite number,
        not an integer where one is required, or out of bounds.
    """
    allowed = _bounds_text(ge=ge, gt=gt, le=le, lt=lt, integer=integer)
    value: Any
    if isinstance(raw, bool):
        raise ConfigError(option, raw, allowed)
    if isinstance(raw, int | float):
        value = raw
    else:
        text = str(raw).strip()
        try:
            value = int(text)
        except ValueError:
            try:
                value = float(text)
            except ValueError:
                raise ConfigError(option, raw, allowed) from None
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(option, value, allowed)
    if integer and not isinstance(value, int):
        if not float(value).is_integer():
            raise ConfigError(option, value, allowed)
        value = int(value)
    ok = (
        (ge is None or value >= ge)
        and (gt is None or value > gt)
        and (le is None or value <= le)
        and (lt is None or value < lt)
    )
    if not ok:
        raise ConfigError(option, value, allowed)
    return value if integer else float(value)


class _NumberAction(argparse.Action):
    """Store a number checked by :func:`parse_number`; a bad value raises ``ConfigError``.

    (A ``type=`` callable would not do: argparse swallows its ``ValueError`` into a generic
    "invalid value" message. ``ConfigError`` raised from an action reaches :func:`main`.)
    """

    def __init__(
        self, option_strings: Sequence[str], dest: str, *, bounds: dict[str, Any], **kwargs: Any
    ) -> None:
        self.bounds = bounds
        super().__init__(option_strings, dest, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        name = option_string or self.option_strings[0]
        setattr(namespace, self.dest, parse_number(name, values, **self.bounds))


def add_number_option(
    parser: argparse.ArgumentParser,
    option: str,
    *,
    default: float | None = None,
    help: str,
    metavar: str | None = None,
    dest: str | None = None,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    integer: bool = False,
) -> argparse.Action:
    """Declare a numeric option (e.g. ``--lambda``) validated by :func:`parse_number`.

    ``default`` is stored as is (it is not validated; ``None`` means "use the scenario's
    value"). The allowed range is appended to ``help``. A bad value on the command line becomes
    ``ecoacc: error: --lambda: got -3; allowed: a number >= 0`` and exit code 2.
    """
    bounds = {"ge": ge, "gt": gt, "le": le, "lt": lt, "integer": integer}
    allowed = _bounds_text(ge=ge, gt=gt, le=le, lt=lt, integer=integer)
    kwargs: dict[str, Any] = {}
    if dest is not None:
        kwargs["dest"] = dest
    return parser.add_argument(
        option,
        action=_NumberAction,
        bounds=bounds,
        default=default,
        metavar=metavar or ("N" if integer else "X"),
        help=f"{help} ({allowed})",
        **kwargs,
    )


def add_scenario_argument(parser: argparse.ArgumentParser) -> argparse.Action:
    """Declare the positional ``SCENARIO`` (a built-in name or a TOML path; default arcadia)."""
    return parser.add_argument(
        "scenario",
        nargs="?",
        default=DEFAULT_SCENARIO,
        metavar="SCENARIO",
        help="built-in scenario name or path of a scenario TOML file "
        f"(default: {DEFAULT_SCENARIO})",
    )


def load_scenario_arg(args: argparse.Namespace):
    """The :class:`~ecoacc.config.scenario.Scenario` named by ``args.scenario``.

    Raises ``ConfigError`` for a missing file, invalid TOML or a failed validation. The
    trade-off options of :func:`add_trade_off_options` (when the command has them and they are
    given) replace the scenario's ``[eco]`` values.
    """
    from ecoacc.config.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    changes = {k: getattr(args, k) for k in ("trade_off", "max_delay_pct") if getattr(args, k, None) is not None}
    if changes:
        scenario = scenario.with_eco(**changes)
    if getattr(args, "v2i_range", None) is not None:
        scenario = scenario.replace(v2i=dataclasses.replace(scenario.v2i, range_m=args.v2i_range))
    if getattr(args, "v2i_queue_length", False):
        scenario = scenario.replace(v2i=dataclasses.replace(scenario.v2i, queue_length=True))
    if getattr(args, "signal_control", None) is not None:
        scenario = scenario.with_signal_control(args.signal_control)
    traffic = getattr(args, "traffic", None)
    if isinstance(traffic, str):  # what the environment would refuse, refused before any worker or node starts
        from ecoacc.choices import TRAFFIC_MODES
        from ecoacc.envs.controls import check_signal_controls

        for mode in {m.strip() for m in traffic.split(",")} & set(TRAFFIC_MODES):
            check_signal_controls(scenario, mode)
    return scenario


def add_v2i_options(p: argparse.ArgumentParser) -> None:
    """``--v2i-range`` (default: the scenario's ``v2i.range_m``) and ``--signal-control``."""
    from ecoacc.choices import SIGNAL_CONTROLS
    from ecoacc.config.scenario import V2I_RANGE_MAX_M

    p.add_argument("--signal-control", dest="signal_control", default=None, choices=SIGNAL_CONTROLS,
                   help="run every signal fixed-time (the timing sheet), fully actuated, or coordinated-actuated "
                   "(the sheet's cycle; built-in environment only); SUMO: fixed or actuated "
                   "(default: each signal's control in the scenario)")
    add_number_option(p, "--v2i-range", dest="v2i_range", metavar="M", gt=0.0, le=V2I_RANGE_MAX_M,
                      help="SPaT only from signals at most M metres ahead (default: the scenario's "
                      "v2i.range_m, where leaving it out means every signal ahead)")
    p.add_argument("--v2i-queue-length", dest="v2i_queue_length", action="store_true",
                   help="the roadside units also broadcast each approach's standing queue (J2735 queueLength; "
                   "default: the scenario's v2i.queue_length)")


def add_trade_off_options(p: argparse.ArgumentParser) -> None:
    """``--trade-off`` and ``--max-delay-pct`` (default: the scenario's ``eco`` values)."""
    from ecoacc.choices import TRADE_OFFS

    p.add_argument("--trade-off", dest="trade_off", default=None, choices=TRADE_OFFS,
                   help="time-budget: least eq. 4 cost within --max-delay-pct of the fastest plan; lambda: "
                   "eq. 4 alone, the paper's (default: the scenario's eco.trade_off)")
    add_number_option(p, "--max-delay-pct", dest="max_delay_pct", metavar="P", ge=0.0, le=100.0,
                      help="time budget: arrive at most P %% later than the fastest plan (default: the "
                      "scenario's eco.max_delay_pct)")


CREATED_OUT_DIRS: list[Path] = []  # --out folders this process created (removed if left empty by an error)


def remove_empty_created_dirs() -> None:
    """Remove the ``--out`` folders this command created and left empty (it failed before
    writing anything): a failed command leaves nothing behind."""
    while CREATED_OUT_DIRS:
        folder = CREATED_OUT_DIRS.pop()
        try:
            folder.rmdir()  # only if empty
        except OSError:
            pass


def out_dir_arg(option: str, raw: str | None) -> Path | None:
    """The output folder of ``option`` (``None`` when not given), created and locked for this
    process (:func:`ecoacc.io.lock_folder`); a file there, an unwritable folder or a folder
    another ecoacc process writes into is a one-line error."""
    if raw is None:
        return None
    if not raw.strip():
        raise ConfigError(option, raw, "a folder path (an empty one would write into the current directory)")
    out = Path(raw)
    if out.exists() and not out.is_dir():
        raise ConfigError(option, raw, "a directory (created if missing), not a file")
    from ecoacc.io import FolderLockedError, lock_folder  # (numpy: not at CLI import)

    if not out.exists():
        CREATED_OUT_DIRS.append(out)
    try:
        return lock_folder(out)
    except FolderLockedError as exc:
        raise ConfigError(option, raw, f"a folder no other ecoacc process is writing into ({exc})") from None
    except OSError as exc:
        raise ConfigError(option, raw, f"a writable directory ({exc.strerror or exc})") from None


def choice_list(option: str, raw: str, allowed: Sequence[str]) -> list[str]:
    """A comma list of names, each one of ``allowed``."""
    items = [x.strip() for x in raw.split(",") if x.strip()]
    bad = [x for x in items if x not in allowed]
    if not items or bad:
        raise ConfigError(option, raw, "a comma list of " + ", ".join(allowed))
    return items
