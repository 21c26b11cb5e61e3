"""The shipped SUMO corridor matches the arcadia scenario; bad network files fail clearly."""

from __future__ import annotations

import dataclasses

import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.sumo import network as sn
from ecoacc.errors import ConfigError, SimulatorError

ARCADIA_STOPS_M = (42.0, 351.0, 610.0, 1190.0, 1509.0, 1764.0, 2050.0, 2456.0)


def test_stop_lines_match_arcadia_within_half_a_metre():
    net = sn.load_corridor()
    assert len(net.stop_lines_m) == len(ARCADIA_STOPS_M)
    for got, want in zip(net.stop_lines_m, ARCADIA_STOPS_M, strict=True):
        assert abs(got - want) <= sn.STOP_LINE_TOL_M, f"stop line at {got} m, scenario {want} m"
    sn.check_scenario_fits(net, load_scenario("arcadia"))


def test_route_is_continuous_and_covers_the_road():
    net = sn.load_corridor()
    for a, b in zip(net.route_lanes, net.route_lanes[1:], strict=False):
        assert abs(a.s_start_m + a.length_m - b.s_start_m) < 1e-6, f"gap between {a} and {b}"
    end = net.route_lanes[-1].s_start_m + net.route_lanes[-1].length_m
    assert end >= load_scenario("arcadia").road.length_m + 100.0
    assert [t.tls_id for t in net.tls] == [f"J{k}" for k in range(1, 9)]


def test_signal_programs_follow_the_scenario():
    sc = load_scenario("arcadia")
    net = sn.load_corridor()
    for sig, links in zip(sc.signals, net.tls, strict=True):
        phases = sn.program_phases(sig, links, "fixed")
        assert sum(float(p["duration"]) for p in phases) == pytest.approx(sig.cycle_s)
        ego = [p["state"][links.ego_link] for p in phases]
        assert ego == ["G", "y", "r", "r", "r", "r"]
        red = sum(float(p["duration"]) for p in phases[2:])
        assert red == pytest.approx(sig.red_s)


def test_corrupt_network_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "broken.net.xml"
    text = (sn.data_dir() / sn.NET_FILE).read_text("utf-8")
    bad.write_text(text[: len(text) // 2], "utf-8")
    with pytest.raises(SimulatorError, match="broken.net.xml"):
        sn.load_corridor(bad)
    other = tmp_path / "other.net.xml"
    other.write_text("<routes/>", "utf-8")
    with pytest.raises(SimulatorError, match="not a SUMO network"):
        sn.load_corridor(other)


def test_scenario_that_does_not_fit_the_network_is_a_config_error():
    sc = load_scenario("arcadia")
    moved = dataclasses.replace(sc.signals[2], position_m=sc.signals[2].position_m + 3.0)
    sc2 = sc.replace(signals=(*sc.signals[:2], moved, *sc.signals[3:]))
    with pytest.raises(ConfigError, match=r"signals\[2\]\.position_m"):
        sn.check_scenario_fits(sn.load_corridor(), sc2)
