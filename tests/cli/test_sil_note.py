"""The note ``ecoacc sil`` prints when a real-time trip did not keep its time scale.

The figures are those of the ``sil`` section of a trip's summary (``ecoacc.sil.launcher``): a
watchdog stop with no fault that silences the ACC is blamed on the late commands, one after
``kill:acc`` is not, and a lockstep trip or a trip without misses prints no note."""

from __future__ import annotations

import pytest

from ecoacc.cli.sil import format_sil, timing_note


def sil_section(*, misses: int, clock: str = "realtime", safe_stop_at_s: float | None = None,
                faults: tuple[dict, ...] = ()) -> dict:
    return {"clock": clock, "time_scale": 10.0, "step_wall_ms": 20.0, "outcome": "completed",
            "deadline_misses": misses, "spat_to_command_ms": {"median": 9.0, "p99": 15.0, "max": 19.0},
            "acc_period_jitter_ms": {"median": 1.0, "p99": 4.0, "max": 30.0}, "dropped_messages": {},
            "degradation": {"reference_sources": {}, "safe_stop_at_s": safe_stop_at_s, "standstill_at_s": None},
            "faults": list(faults)}


def test_a_watchdog_stop_without_a_fault_is_put_down_to_the_late_commands():
    note = timing_note(sil_section(misses=13, safe_stop_at_s=11.0))
    assert note is not None
    assert "13 commands came after their tick" in note and "20 ms of wall time" in note
    assert "no injected fault silencing the ACC" in note and "--time-scale" in note and "--clock lockstep" in note
    assert "  note             the vehicle interface's watchdog" in format_sil(sil_section(misses=13,
                                                                                          safe_stop_at_s=11.0))


@pytest.mark.parametrize("fault", [
    {"spec": "kill:acc@6", "kind": "kill", "target": "acc"},
    {"spec": "restart:acc@6", "kind": "restart", "target": "acc"},
    {"spec": "bus-off@6", "kind": "bus-off", "target": "acc"},
    {"spec": "drop:can=50%", "kind": "drop", "target": "can"},
])
def test_a_watchdog_stop_after_a_fault_that_silences_the_acc_is_the_faults(fault):
    note = timing_note(sil_section(misses=5, safe_stop_at_s=7.0, faults=(fault,)))
    assert note is not None and "watchdog" not in note
    assert note.startswith("5 commands came after their tick")


def test_a_fault_elsewhere_does_not_explain_a_watchdog_stop():
    fault = {"spec": "kill:planner@6", "kind": "kill", "target": "planner"}
    note = timing_note(sil_section(misses=9, safe_stop_at_s=7.0, faults=(fault,)))
    assert note is not None and "no injected fault silencing the ACC" in note


@pytest.mark.parametrize("section", [sil_section(misses=0), sil_section(misses=0, safe_stop_at_s=7.0),
                                     sil_section(misses=4, clock="lockstep")])
def test_no_note_without_misses_on_the_realtime_clock(section):
    assert timing_note(section) is None
    assert "note" not in format_sil(section)
