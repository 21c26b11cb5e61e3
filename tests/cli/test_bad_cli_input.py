"""Bad command lines that used to run, write into the wrong place, or fail with a traceback: each
is now a one-line error with exit status 2 before anything runs, and leaves no output behind.

Found by an audit of every subcommand against the rule that a bad option names the field, the
value and what is allowed."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from test_cli import EXIT_USAGE, assert_one_line_error

from ecoacc.cli import main

COORDINATED = """extends = "arcadia"
[[signals]]
position_m = 500.0
cycle_s = 90.0
red_s = 40.0
yellow_s = 4.0
control = "coordinated"
"""


def _run(argv: list[str], capsys) -> str:
    assert main(argv) == EXIT_USAGE
    return capsys.readouterr().err


@pytest.mark.parametrize("command", [
    ["run", "arcadia"], ["plan", "arcadia"], ["sweep", "arcadia", "--lambda", "5"], ["campaign", "--runs", "1"],
    ["history", "simulate", "arcadia", "--hours", "0.01"],
])
def test_an_empty_out_is_refused_not_the_current_directory(command, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = _run([*command, "--out", ""], capsys)
    assert_one_line_error(err, "--out", "got ''", "a folder path")
    assert list(tmp_path.iterdir()) == []


def test_a_time_scale_without_the_realtime_loop_is_refused(capsys, tmp_path):
    err = _run(["run", "arcadia", "--time-scale", "5", "--out", str(tmp_path / "r")], capsys)
    assert_one_line_error(err, "--time-scale", "got 5.0", "only with --realtime")
    assert not (tmp_path / "r").exists()


def test_an_experiment_with_a_file_for_out_is_refused_before_it_runs(capsys, tmp_path):
    f = tmp_path / "afile"
    f.write_text("")
    err = _run(["experiment", "fig8", "--out", str(f)], capsys)
    assert_one_line_error(err, "--out", "not a file")


@pytest.mark.skipif(not Path("/proc/sys").is_dir(), reason="needs Linux's read-only /proc/sys")
def test_a_report_into_a_folder_it_cannot_write_is_a_one_line_error(capsys):
    err = _run(["report", "/proc/sys"], capsys)
    assert_one_line_error(err, "DIR", "/proc/sys", "report.html can be written into")


@pytest.mark.parametrize("command", [
    ["run", "--traffic", "sumo"],
    ["compare", "--traffic", "sumo", "--seeds", "2"],
    ["sweep", "--traffic", "builtin,sumo", "--lambda", "5", "--out", "{out}"],
    ["campaign", "--traffic", "sumo", "--runs", "1", "--out", "{out}"],
    ["sil", "--traffic", "sumo", "--out", "{out}"],
])
def test_a_coordinated_corridor_in_sumo_is_refused_before_any_worker_or_node(command, capsys, tmp_path):
    """SUMO runs fixed or actuated programs only; the environment's refusal used to surface as a
    worker's traceback (sil, compare), a campaign's failed run or a sweep of errors."""
    sc = tmp_path / "coord.toml"
    sc.write_text(COORDINATED)
    out = tmp_path / "out"
    argv = [command[0], str(sc), *(a.replace("{out}", str(out)) for a in command[1:])]
    err = _run(argv, capsys)
    assert_one_line_error(err, "signals[].control", "coordinated", "with SUMO")
    assert not out.exists()


@pytest.mark.skipif(os.path.exists("/sys/class/net/vcan0"), reason="this machine has vcan0")
def test_sil_on_a_socketcan_channel_the_machine_lacks_is_refused_before_the_nodes(capsys, tmp_path):
    """The four nodes each failed to open it, after a two-minute wait and with tracebacks."""
    out = tmp_path / "out"
    err = _run(["sil", "arcadia", "--can-interface", "socketcan", "--can-channel", "vcan0", "--out", str(out)], capsys)
    assert_one_line_error(err, "--can-channel", "got 'vcan0'", "a SocketCAN interface of this machine")
    assert not out.exists()


@pytest.mark.parametrize("command", [["sweep", "arcadia", "--lambda", "5"], ["campaign", "--runs", "1"]])
def test_a_malformed_dask_scheduler_address_is_a_one_line_error(command, capsys, tmp_path):
    """``notanaddress`` used to end in dask's ``ValueError: missing port number`` traceback."""
    pytest.importorskip("distributed")
    err = _run([*command, "--scheduler", "notanaddress", "--out", str(tmp_path / "out")], capsys)
    assert_one_line_error(err, "scheduler", "got 'notanaddress'", "a running Dask scheduler")
