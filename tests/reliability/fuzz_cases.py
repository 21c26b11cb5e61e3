"""Shared by the fuzz test and benchmarks/fuzz_inputs.py: one fuzzed input, judged.

``check_document(doc)`` / ``check_text(text)``: a mutated scenario document must load or raise
ConfigError, and a loaded one must size its planner (``check_planner_size``) and lay out its
signals' crossing windows up to the deadline without a crash, a hang or an allocation beyond the
limits. ``check_replay(spec)``: a mutated replay document must validate (``spec_parts``) or
raise ConfigError. ``check_record(path)``: a damaged campaign record is judged unusable, never a
traceback. ``check_cli(argv)``: ``ecoacc.cli.main(argv)`` must return 0, or 2 with exactly one
``ecoacc: error:`` line on stderr; the heavy work behind a valid command (the closed-loop
episode, the DP solve) is replaced by a stub that still builds the environment, so the parsing
and validation paths are what is fuzzed. Any other outcome is returned as a problem string.
"""

from __future__ import annotations

import contextlib
import io
import tomllib
import traceback
from unittest import mock

import tomli_w

from ecoacc.cli import main
from ecoacc.config.scenario import scenario_from_mapping
from ecoacc.errors import ConfigError


def check_document(doc: dict) -> str | None:
    from ecoacc.models.signals import SignalForecast
    from ecoacc.planning.budget import check_planner_size

    try:
        sc = scenario_from_mapping(doc)
        check_planner_size(sc)
        for sig in sc.signals:
            SignalForecast(sig).crossing_windows(0.0, sc.eco.max_travel_time_s, sc.eco.reliability)
    except ConfigError:
        return None
    except Exception:  # noqa: BLE001
        return traceback.format_exc(limit=4)
    return None


def check_replay(spec: dict) -> str | None:
    from ecoacc.reliability.replay import spec_parts

    try:
        spec_parts(spec)
    except ConfigError:
        return None
    except Exception:  # noqa: BLE001
        return traceback.format_exc(limit=4)
    return None


def check_record(path) -> str | None:
    from ecoacc.reliability.campaign import load_record

    try:
        rec, why = load_record(path)
    except Exception:  # noqa: BLE001
        return traceback.format_exc(limit=4)
    return None if rec is None or isinstance(rec, dict) else f"{path}: {rec!r}"


def check_text(text: str) -> str | None:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return None  # load_scenario turns this into ConfigError (checked through the CLI)
    return check_document(data)


def dump(doc: dict) -> str | None:
    try:
        return tomli_w.dumps(doc)
    except Exception:  # noqa: BLE001 - e.g. NaN keys: not a TOML document
        return None


class _Stub:
    def __init__(self, *a, **k):
        pass


def _fake_run_one(scenario, *, controller, traffic, seed, lam=None, reliability=None, **kw):
    from ecoacc.experiments.runs import make_env
    from ecoacc.sim.loop import LoopOptions

    LoopOptions(controller=controller, lam=lam, reliability=reliability)
    make_env(scenario, traffic).close()
    raise _Done


def _fake_compare(scenario, *, traffic, seeds, lam=None, reliability=None, out_dir=None, controllers=None,
                  progress=None, workers=1):
    from ecoacc.experiments.runs import make_env

    make_env(scenario, traffic).close()
    raise _Done


class _Done(Exception):
    """The stubbed command reached the library call: it runs."""


def check_cli(argv: list[str]) -> str | None:
    err, out = io.StringIO(), io.StringIO()
    with (
        mock.patch("ecoacc.experiments.runs.run_one", _fake_run_one),
        mock.patch("ecoacc.experiments.runs.compare", _fake_compare),
        mock.patch("ecoacc.planning.dp.EcoPlanner.solve", side_effect=_Done),
        contextlib.redirect_stderr(err),
        contextlib.redirect_stdout(out),
    ):
        try:
            code = main(argv)
        except _Done:
            return None
        except BaseException:  # noqa: BLE001
            return f"{argv!r}: raised\n{traceback.format_exc(limit=4)}"
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    if code == 0:
        return None
    if code == 2 and len(lines) == 1 and lines[0].startswith("ecoacc: error:"):
        return None
    return f"{argv!r}: exit {code}, stderr {err.getvalue()!r}"
