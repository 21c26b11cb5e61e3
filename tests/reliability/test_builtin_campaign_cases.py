"""Built-in campaign runs that found a defect, re-run from the specs pinned in ``cases/`` with
their faults (a change of the campaign's draws does not change these cases).

* run 307 of the 1,000-run campaign (seed 2019): an invalid-value fault gave the radar track a
  NaN; the ACC rejects such a track, but the planner's queue view read it and raised
  ("cannot convert float NaN to integer"), an error instead of a trip.
"""

from __future__ import annotations

import json
from pathlib import Path

from ecoacc.reliability.campaign import run_spec

CASES = Path(__file__).with_name("cases")


def test_run_307_an_invalid_radar_value_is_no_queue_information():
    spec = json.loads((CASES / "builtin_run000307.json").read_text())
    spec.pop("_about")
    ep = run_spec(spec)
    s = ep.result.summary
    assert s.completed and s.collisions == 0 and s.red_light_violations == 0
    assert ep.result.truth is not None
