"""The paper's experiments run headless and write valid JSON, CSV and PNG; the jump finder."""

from __future__ import annotations

import json

import pytest
from small_scenario import small_scenario

from ecoacc.errors import ConfigError
from ecoacc.experiments.paper import EXPERIMENTS, FIG9_CASES, run_experiment
from ecoacc.experiments.pareto import find_jump

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
LAMBDAS = (10.0, 100.0)


@pytest.fixture(scope="module")
def experiments(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    return out, {
        r.name: r for r in run_experiment("all", small_scenario(), out, lambdas=LAMBDAS, workers=2)
    }


def assert_png(path):
    import matplotlib.image

    assert path.read_bytes()[:8] == PNG_SIGNATURE, path
    h, w = matplotlib.image.imread(path).shape[:2]
    assert h > 100 and w > 100, (path, h, w)


def test_every_experiment_writes_json_csv_png(experiments):
    out, results = experiments
    assert len(results) == len(EXPERIMENTS)
    for res in results.values():
        suffixes = {p.suffix for p in res.files}
        assert {".json", ".csv", ".png"} <= suffixes, res.name
        for p in res.files:
            assert p.is_file() and p.stat().st_size > 0, p
            if p.suffix == ".png":
                assert_png(p)
        data = json.loads(next(p for p in res.files if p.suffix == ".json").read_text())
        assert data["experiment"] == res.name and data["scenario"] == "arcadia-small"


def test_fig6_reports_the_reduction_against_acc_only(experiments):
    d = experiments[1]["fig6_cumulative_fuel"].data
    run = d["runs"][0]
    eco, acc = run["eco-acc"]["fuel_equiv_g"], run["acc-only"]["fuel_equiv_g"]
    if eco is None:
        pytest.skip("FASTSim not installed")
    assert run["reduction_pct"] == pytest.approx((1 - eco / acc) * 100)
    # the claim of the figure, not only its arithmetic: ECO-ACC burns less fuel than ACC-only
    # on the same trip (here 28.8 against 31.2 g)
    assert eco < acc and run["reduction_pct"] > 0.0
    assert d["paper_reduction_pct"] == 41.0


def test_fig7_pareto_has_every_lambda_and_both_traffic_modes(experiments):
    d = experiments[1]["fig7_pareto"].data
    eco = {(p["traffic"], p["lambda"]) for p in d["points"] if p["controller"] == "eco-acc"}
    assert eco == {(t, lam) for t in ("builtin", "none") for lam in LAMBDAS}
    assert {p["traffic"] for p in d["points"] if p["controller"] == "acc-only"} == {
        "builtin",
        "none",
    }
    assert d["errors"] == 0


def test_fig9_has_the_four_planning_cases_and_acc_only(experiments):
    d = experiments[1]["fig9_online_offline"].data
    assert list(d["cases"]) == [c[0] for c in FIG9_CASES]
    assert isinstance(d["offline_with_traffic"], str)


def test_find_jump_names_the_lambdas_and_the_changed_window():
    pts = [
        {"lambda": lam, "travel_time_s": t, "wheel_energy_kwh": e, "windows": w}
        for lam, t, e, w in [
            (10, 300.0, 0.18, [0, 2]),
            (30, 298.0, 0.185, [0, 2]),
            (50, 297.0, 0.19, [0, 2]),
            (65, 296.0, 0.192, [0, 2]),
            (70, 262.0, 0.25, [0, 1]),
            (90, 261.0, 0.26, [0, 1]),
        ]
    ]
    j = find_jump(pts)
    assert (j["lambda_before"], j["lambda_after"]) == (65, 70)
    assert j["changed_windows"] == [{"signal_index": 1, "window_before": 2, "window_after": 1}]
    assert "signal 2" in j["explanation"]
    smooth = [dict(p, travel_time_s=300.0 - i) for i, p in enumerate(pts)]
    assert find_jump(smooth) is None


def test_unknown_experiment_or_option_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="experiment"):
        run_experiment("fig10", small_scenario(), tmp_path)
    with pytest.raises(ConfigError, match="lambdas"):
        run_experiment("fig6", small_scenario(), tmp_path, lambdas=(1.0,))
