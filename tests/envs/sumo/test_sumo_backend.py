"""Finding SUMO's executables (no SUMO needed: fake homes and modules)."""

from __future__ import annotations

import stat
import sys
import types

from ecoacc.envs.sumo.backend import sumo_tool


def _fake_exe(folder, name="sumo"):
    (folder / "bin").mkdir(parents=True)
    exe = folder / "bin" / name
    exe.write_text("#!/bin/sh\n")
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return exe


def test_a_sumo_module_without_sumo_home_is_not_the_wheel(monkeypatch, tmp_path):
    """A folder named ``sumo`` on sys.path (this tests/envs/sumo one, when tests/envs is on it)
    imports as a namespace package without ``SUMO_HOME``: it is skipped, not an AttributeError."""
    monkeypatch.setitem(sys.modules, "sumo", types.ModuleType("sumo"))
    monkeypatch.delenv("SUMO_HOME", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # nothing on PATH
    assert sumo_tool("sumo") is None
    exe = _fake_exe(tmp_path / "home")
    monkeypatch.setenv("SUMO_HOME", str(tmp_path / "home"))
    assert sumo_tool("sumo") == str(exe)


def test_the_wheel_comes_before_sumo_home(monkeypatch, tmp_path):
    wheel = types.ModuleType("sumo")
    wheel.SUMO_HOME = str(tmp_path / "wheel")
    monkeypatch.setitem(sys.modules, "sumo", wheel)
    exe = _fake_exe(tmp_path / "wheel")
    _fake_exe(tmp_path / "home")
    monkeypatch.setenv("SUMO_HOME", str(tmp_path / "home"))
    assert sumo_tool("sumo") == str(exe)
