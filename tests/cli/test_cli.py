"""The ``ecoacc`` command line: scenario show/list, one-line errors with exit code 2."""

from __future__ import annotations

import argparse
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from ecoacc.cli import add_number_option, main, parse_number
from ecoacc.cli import app as cli_app
from ecoacc.cli import options as cli_options
from ecoacc.cli import scenario as cli_scenario
from ecoacc.config.scenario import load_scenario, scenario_from_mapping
from ecoacc.errors import ConfigError

REPO_ROOT = Path(__file__).resolve().parents[2]
EXIT_USAGE = 2


def run_module(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ecoacc", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO_ROOT,
    )


def assert_one_line_error(stderr: str, *fragments: str) -> None:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("ecoacc: error: "), stderr
    assert "Traceback" not in stderr
    for f in fragments:
        assert f in lines[0], (f, stderr)


# -- scenario show / list ---------------------------------------------------------------------


def test_scenario_show_default_is_arcadia_and_round_trips(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    assert main(["scenario", "show"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert scenario_from_mapping(tomllib.loads(out)) == load_scenario("arcadia")
    # the output is a scenario file: show it again, byte for byte the same scenario text
    path = tmp_path / "resolved.toml"
    path.write_text(out, encoding="utf-8")
    assert load_scenario(path) == load_scenario("arcadia")
    assert main(["scenario", "show", str(path)]) == 0
    out2, _ = capsys.readouterr()
    assert out2.split("\n", 1)[1] == out.split("\n", 1)[1]  # only the comment line names the source


def test_scenario_show_is_fully_resolved(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenario", "show", "arcadia"]) == 0
    doc = tomllib.loads(capsys.readouterr().out)
    # sections absent from arcadia.toml appear with their defaults
    assert {"acc", "traffic", "eco", "road", "vehicle", "signals"} <= set(doc)
    assert doc["acc"]["horizon_steps"] == load_scenario("arcadia").acc.horizon_steps
    assert all("queue_delay_s" in s and "adaptive" in s for s in doc["signals"])


def test_scenario_show_as_module() -> None:
    proc = run_module("scenario", "show")
    assert proc.returncode == 0, proc.stderr
    assert scenario_from_mapping(tomllib.loads(proc.stdout)) == load_scenario("arcadia")


def test_scenario_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenario", "list"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split()[0] == "arcadia"
    assert "Arcadia" in out


# -- errors -----------------------------------------------------------------------------------


def test_bad_scenario_path_is_one_line_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    missing = str(tmp_path / "nope.toml")
    assert main(["scenario", "show", missing]) == EXIT_USAGE
    out, err = capsys.readouterr()
    assert out == ""
    assert_one_line_error(err, "scenario: got", "nope.toml", "allowed:")


def test_bad_scenario_path_as_module(tmp_path: Path) -> None:
    proc = run_module("scenario", "show", str(tmp_path / "nope.toml"))
    assert proc.returncode == EXIT_USAGE
    assert proc.stdout == ""
    assert_one_line_error(proc.stderr, "scenario: got", "nope.toml")


@pytest.mark.parametrize(
    ("old", "new", "fragments"),
    [
        ("red_s = 38.0", "red_s = 90.0", ("signals[0].red_s: got 90.0", "allowed:")),
        ("lambda = 5.0", "lambda = -3.0", ("eco.lambda: got -3.0", "allowed: a number >= 0")),
        ("length_m = 2600.0", "length_m = 2600.0.0", ("scenario: got", "valid TOML")),
    ],
)
def test_invalid_scenario_file_is_one_line_exit_2(
    old: str,
    new: str,
    fragments: tuple[str, ...],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    from importlib import resources

    text = resources.files("ecoacc.data.scenarios").joinpath("arcadia.toml").read_text("utf-8")
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    assert main(["scenario", "show", str(path)]) == EXIT_USAGE
    out, err = capsys.readouterr()
    assert out == ""
    assert_one_line_error(err, *fragments)


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        ([], "required: COMMAND"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        (["scenario"], "required: ACTION"),
        (["scenario", "shwo"], "invalid choice: 'shwo'"),
        (["scenario", "show", "--colour"], "unrecognized arguments: --colour"),
        (["scenario", "show", "a", "b"], "unrecognized arguments: b"),
    ],
)
def test_usage_errors_are_one_line_exit_2(
    argv: list[str], fragment: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == EXIT_USAGE
    _, err = capsys.readouterr()
    assert_one_line_error(err, fragment, "--help")


def test_usage_error_as_module() -> None:
    proc = run_module("scenario", "frobnicate")
    assert proc.returncode == EXIT_USAGE
    assert_one_line_error(proc.stderr, "invalid choice")


@pytest.mark.parametrize(
    "argv", [["--help"], ["scenario", "--help"], ["scenario", "show", "--help"]]
)
def test_help_exits_0(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 0
    assert "usage: ecoacc" in capsys.readouterr().out


# -- the helpers for the other commands -------------------------------------------------------


@pytest.mark.parametrize(
    ("raw", "bounds", "match"),
    [
        ("-3", {"ge": 0.0}, r"^--x: got -3; allowed: a number >= 0$"),
        ("-0.5", {"ge": 0.0}, r"^--x: got -0\.5; allowed: a number >= 0$"),
        ("0", {"gt": 0.0}, r"^--x: got 0; allowed: a number > 0$"),
        ("1.5", {"ge": 0.0, "le": 1.0}, r"^--x: got 1\.5; allowed: a number >= 0 and <= 1$"),
        ("1", {"lt": 1.0}, r"^--x: got 1; allowed: a number < 1$"),
        ("abc", {"ge": 0.0}, r"^--x: got 'abc'; allowed: a number >= 0$"),
        ("", {}, r"^--x: got ''; allowed: a number$"),
        ("nan", {}, r"^--x: got nan; allowed: a number$"),
        ("inf", {"ge": 0.0}, r"^--x: got inf; allowed: a number >= 0$"),
        ("2.5", {"ge": 2, "integer": True}, r"^--x: got 2\.5; allowed: an integer >= 2$"),
        ("1", {"ge": 2, "integer": True}, r"^--x: got 1; allowed: an integer >= 2$"),
        ("four", {"integer": True}, r"^--x: got 'four'; allowed: an integer$"),
    ],
)
def test_parse_number_rejects(raw: str, bounds: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as info:
        parse_number("--x", raw, **bounds)
    assert info.value.field == "--x"


@pytest.mark.parametrize(
    ("raw", "bounds", "expected"),
    [
        ("0", {"ge": 0.0}, 0.0),
        ("70", {"ge": 0.0, "le": 1000.0}, 70.0),
        ("1e-3", {"gt": 0.0}, 1e-3),
        (" 2.5 ", {}, 2.5),
        ("40", {"ge": 2, "integer": True}, 40),
        ("8.0", {"integer": True}, 8),
        (3, {"ge": 0.0}, 3.0),
    ],
)
def test_parse_number_accepts(raw: str, bounds: dict, expected: float) -> None:
    value = parse_number("--x", raw, **bounds)
    assert value == expected
    assert type(value) is (int if bounds.get("integer") else float)


def _parser_with_lambda() -> argparse.ArgumentParser:
    parser = cli_options.Parser(prog="ecoacc")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("demo")
    add_number_option(p, "--lambda", dest="lam", default=None, ge=0.0, help="travel-time weight")
    add_number_option(p, "--horizon-steps", default=40, ge=2, integer=True, help="N_p")
    p.set_defaults(func=lambda args: print(f"lam={args.lam} n={args.horizon_steps}") or 0)
    return parser


def test_add_number_option_parses_and_defaults() -> None:
    args = _parser_with_lambda().parse_args(["demo", "--lambda", "70", "--horizon-steps=12"])
    assert args.lam == 70.0 and args.horizon_steps == 12
    args = _parser_with_lambda().parse_args(["demo"])
    assert args.lam is None and args.horizon_steps == 40


def test_add_number_option_error_goes_through_main(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(cli_app, "build_parser", _parser_with_lambda)
    assert main(["demo", "--lambda", "-3"]) == EXIT_USAGE
    assert capsys.readouterr().err == "ecoacc: error: --lambda: got -3; allowed: a number >= 0\n"
    assert main(["demo", "--horizon-steps", "1.5"]) == EXIT_USAGE
    assert_one_line_error(
        capsys.readouterr().err, "--horizon-steps: got 1.5; allowed: an integer >= 2"
    )
    assert main(["demo", "--lambda=0.5"]) == 0
    assert capsys.readouterr().out == "lam=0.5 n=40\n"


def test_handler_errors_are_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def failing(args: argparse.Namespace) -> int:
        raise ConfigError("eco.reliability", 2.0, "a number >= 0 and <= 1\n(second line)")

    monkeypatch.setattr(cli_scenario, "_cmd_scenario_list", failing)
    assert main(["scenario", "list"]) == EXIT_USAGE
    assert_one_line_error(capsys.readouterr().err, "eco.reliability: got 2.0")


def _leaf_parsers(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
        return
    for name, child in subs[0].choices.items():
        yield from _leaf_parsers(child, (*path, name))


def test_every_command_has_a_cmd_handler() -> None:
    leaves = dict(_leaf_parsers(cli_app.build_parser()))
    assert ("scenario", "show") in leaves and ("scenario", "list") in leaves
    for path, parser in leaves.items():
        func = parser.get_default("func")
        assert callable(func), path
        assert func.__name__.startswith("_cmd_"), (path, func.__name__)
        for action in parser._actions:  # kebab-case options
            for opt in action.option_strings:
                assert opt == opt.lower() and "_" not in opt, (path, opt)


def test_import_has_no_side_effects() -> None:
    code = (
        "import sys, ecoacc.cli; "
        "heavy = [m for m in ('numpy', 'scipy', 'numba', 'ecoacc.config.scenario', 'tomli_w') "
        "if m in sys.modules]; print(heavy)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
    assert proc.stderr == ""


def test_console_script_is_declared() -> None:
    meta = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text("utf-8"))
    assert meta["project"]["scripts"]["ecoacc"] == "ecoacc.cli:main"


def test_version_has_one_source(capsys: pytest.CaptureFixture[str]) -> None:
    """``ecoacc --version`` prints the package version, which is also the installed metadata's."""
    import importlib.metadata

    import ecoacc

    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"ecoacc {ecoacc.__version__}\n"
    assert importlib.metadata.version("ecoacc") == ecoacc.__version__
    meta = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text("utf-8"))
    assert "version" not in meta["project"] and "version" in meta["project"]["dynamic"]


def test_a_fresh_numba_cache_gets_a_one_line_notice(tmp_path):
    """Oracle: numba's own cache. With NUMBA_CACHE_DIR an empty folder every kernel is missing
    from it and the first planner or traffic model of the process logs one line saying so (once);
    once a kernel has been called (and so compiled and saved there), it is no longer listed
    while the others still are."""
    import os
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from ecoacc.jit_cache import notice_once, uncached_kernels\n"
        "from ecoacc.planning import kernel\n"
        "before = uncached_kernels()\n"
        "assert notice_once() and not notice_once()\n"
        "kernel._first_cell(1.0, 0.0, 0.25, 0, 10)\n"
        "after = uncached_kernels()\n"
        "name = 'ecoacc.planning.kernel._first_cell'\n"
        "sys.exit(0 if len(before) >= 10 and name in before and name not in after "
        "and len(after) == len(before) - 1 else 1)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)},
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "compiling" in lines[0] and "numba kernels" in lines[0]
