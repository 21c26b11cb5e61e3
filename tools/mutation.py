#!/usr/bin/env python3
"""Mutation testing of the safety-critical code: how many deliberate bugs the tests catch.

Two parts, each a separate command (neither runs in ``python -m pytest``):

``python tools/mutation.py named``
    The mutants that matter most, written by hand: each disables or weakens one safety or energy
    figure (the red-light counter, the collision counter, the evaluator's red check, the energy
    integral, the green margin, the stop-line rows, ...). Each is applied to a scratch copy of the
    tree and the tests named for it are run; every one of them must fail. About 5 minutes on 2
    cores; this is the fast subset.

``python tools/mutation.py mutmut [GROUP ...]``
    mutmut 3 (``pip install -e '.[mutation]'``) over each group's modules with the tests that
    guard them, in a scratch copy; prints killed / survived / no test / timeout per module and the
    mutation score, ``killed / (all - documented equivalent)``, where the equivalent mutants are
    the ones listed in ``tools/mutation_survivors.md`` (one per line, ``- `name` ...``).
    ``--json FILE`` writes the counts and the surviving mutants.

Exit status: 0 when every named mutant is caught (``named``) or every group's score reaches
``--min-score`` (``mutmut``, default 0: report only); 1 otherwise; 2 for a bad argument.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SURVIVORS_FILE = ROOT / "tools" / "mutation_survivors.md"


@dataclass(frozen=True)
class Named:
    """A hand-written mutant: replace ``old`` (which must occur exactly once) by ``new``."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


NAMED: tuple[Named, ...] = (
    Named("live red-light counter disabled", "src/ecoacc/sim/summary.py",
          "            if c.phase == Phase.RED:\n", "            if False:\n",
          ("tests/sim/test_counters_count.py",)),
    Named("evaluator's red check disabled", "src/ecoacc/evaluation/truth.py",
          "if _in_red(tc, red_windows[i]))", "if False)",
          ("tests/sim/test_counters_count.py", "tests/evaluation/test_truth.py")),
    Named("live collision counter disabled", "src/ecoacc/sim/summary.py",
          "            self.collisions += 1\n", "            self.collisions += 0\n",
          ("tests/sim/test_counters_count.py",)),
    Named("evaluator's contacts dropped", "src/ecoacc/evaluation/truth.py",
          "        if hit and not prev_hit:\n", "        if False:\n",
          ("tests/sim/test_counters_count.py", "tests/evaluation/test_truth.py")),
    Named("live energy -10 %", "src/ecoacc/sim/summary.py",
          "self.energy_j += max(info.applied_torque_nm", "self.energy_j += 0.9 * max(info.applied_torque_nm",
          ("tests/sim/test_energy_oracles.py",)),
    Named("evaluator's energy -10 %", "src/ecoacc/evaluation/truth.py",
          "energy = float(np.sum(", "energy = 0.9 * float(np.sum(",
          ("tests/sim/test_energy_oracles.py", "tests/evaluation/test_truth.py")),
    Named("planner's reported energy -20 %", "src/ecoacc/planning/dp.py",
          "wheel_energy_kwh=energy_j / J_PER_KWH,", "wheel_energy_kwh=0.8 * energy_j / J_PER_KWH,",
          ("tests/planning/test_plan_energy.py",)),
    Named("speeding never counted", "src/ecoacc/evaluation/metrics.py",
          "    over = excess > SPEEDING_TOL_MPS\n", "    over = excess > np.inf\n",
          ("tests/sim/test_summary.py", "tests/evaluation/test_truth.py")),
    Named("d_min breaches never counted", "src/ecoacc/evaluation/metrics.py",
          "    below = np.isfinite(gap) & (gap < floor) & (gap > 0.0)\n",
          "    below = np.isfinite(gap) & (gap < 0.0) & (gap > 0.0)\n",
          ("tests/sim/test_summary.py", "tests/evaluation/test_truth.py")),
    Named("green margin forced to 0", "src/ecoacc/control/signal_logic.py",
          "< t_green + acc.green_margin_s)", "< t_green + 0.0 * acc.green_margin_s)",
          ("tests/control/test_close_signals.py::test_a_red_is_held_until_green_margin_s_after_the_broadcast_green",)),
    Named("shifted plan across a red line used", "src/ecoacc/control/fallback.py",
          "    if red_now and context[0] is not None and", "    if False and red_now and context[0] is not None and",
          ("tests/control/test_fallback.py",)),
    Named("shifted plan used closer than d_min", "src/ecoacc/control/fallback.py",
          "    if gap_m is not None and (gap_m < acc.d_min_m or", "    if False and (gap_m < acc.d_min_m or",
          ("tests/control/test_fallback.py",)),
    Named("hard stop-line rows made soft", "src/ecoacc/control/mpc.py",
          "stop, go, soft = md == TL_HARD, md == TL_GO, md == TL_SOFT",
          "stop, go, soft = md == -1, md == TL_GO, (md == TL_SOFT) | (md == TL_HARD)",
          ("tests/control/test_stop_line_rows.py",)),
    Named("stale SPaT never treated as red", "src/ecoacc/control/guard.py",
          "            if expired_red or reach:\n", "            if expired_red:\n",
          ("tests/control/test_guard.py",)),
    Named("lost radar track dropped at once", "src/ecoacc/control/guard.py",
          "        limit = hold + (self.options.radar_phantom_s if phantom else 0.0)\n",
          "        limit = -1.0\n",
          ("tests/control/test_guard.py",)),
    Named("the loop ignores the guard's output", "src/ecoacc/sim/loop.py",
          "            return guard.filter(obs)\n", "            guard.filter(obs)\n            return obs\n",
          ("tests/sim/test_loop_paths.py",)),
    Named("an emergency never lifts comfort", "src/ecoacc/control/controller.py",
          "        if need > limit:\n", "        if False:\n",
          ("tests/control/test_controller_rules.py", "tests/control/test_comfort.py")),
    Named("the planner never waits at a standstill", "src/ecoacc/planning/kernel.py",
          "    can_wait = wait_max > 0.0 and v <= STANDSTILL_MPS\n", "    can_wait = False\n",
          ("tests/planning/test_dp_wait.py",)),
    Named("a time budget's deadline never set again on news", "src/ecoacc/planning/dp.py",
          "            news_s = max(new - earliest, BUDGET_TOL_S, BUDGET_NEWS_FRACTION * self._budget_trip_s)",
          "            news_s = math.inf",
          ("tests/planning/test_trade_off.py",)),
    Named("an emergency drops the comfort rows", "src/ecoacc/control/mpc.py",
          "        w_comfort = acc.w_comfort if inp.comfort else min(acc.w_comfort_emergency, acc.w_comfort)\n",
          "        w_comfort = acc.w_comfort if inp.comfort else 0.0\n",
          ("tests/control/test_comfort.py",)),
    Named("the MPC's d_min row dropped", "src/ecoacc/control/mpc.py",
          '            lo[rows("front_gap")] = self.front_gap_floor_m(x0, lead)\n',
          '            lo[rows("front_gap")] = -INF\n',
          ("tests/control/test_mpc_rows.py",)),
    Named("d_min from step 1 behind a faster cut-in", "src/ecoacc/control/mpc.py",
          "        return np.minimum(floor, np.maximum.accumulate(held))\n", "        return floor\n",
          ("tests/control/test_mpc_rows.py::test_a_faster_lead_inside_d_min_is_given_the_gap_back_at_its_own_pace",)),
    Named("a drag-slope refresh lost when its solve ends before the solver", "src/ecoacc/control/mpc.py",
          "        self._refresh_A = self._refresh_A or refresh\n", "        self._refresh_A = refresh\n",
          ("tests/control/test_mpc_warm_start.py::"
           "test_a_drag_slope_refreshed_on_a_solve_the_solver_never_saw_reaches_the_next_one",)),
    Named("DAQP's soft rows as hard rows", "src/ecoacc/control/qp_daqp.py",
          "        self._sense[len(self._iw) + n_hard:] = SENSE_SOFT\n",
          "        self._sense[len(self._iw) + n_hard:] = 0\n",
          ("tests/control/test_qp_daqp.py", "tests/control/test_mpc_slacks.py")),
    Named("a freed bound kept in DAQP's working set", "src/ecoacc/control/qp_daqp.py",
          "            reseeded = stale or not self._trust_set\n", "            reseeded = not self._trust_set\n",
          ("tests/control/test_qp_daqp.py",)),
    Named("a drawn SUMO corridor's queue history at the base demand", "src/ecoacc/history/queue_history.py",
          "seed, signals=signals, demand_scale=demand_scale,\n",
          "seed, signals=signals, demand_scale=1.0,\n",
          ("tests/history/test_queue_history.py",)),
    Named("a lead the radar saw leave the lane kept as a phantom", "src/ecoacc/control/guard.py",
          "        elif cut_out and self._lead is not None:\n",
          "        elif False:\n",
          ("tests/control/test_guard.py",)),
    Named("an oversaturated signal planned on its overflowing queue", "src/ecoacc/history/queue_history.py",
          "    if oversaturated(x, reliability):\n",
          "    if False:\n",
          ("tests/history/test_queue_history.py",)),
)


def _copy_tree(dst: Path) -> None:
    """The tracked files of the working tree (with their working-tree contents) into ``dst``."""
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           check=True, capture_output=True).stdout.split(b"\0")
    for raw in files:
        if not raw:
            continue
        rel = raw.decode()
        src = ROOT / rel
        if src.is_file():
            (dst / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / rel)


def _pytest(tree: Path, tests: tuple[str, ...], log) -> int:
    env = {**os.environ, "PYTHONPATH": str(tree / "src")}  # the mutated copy, not the installed tree
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-n", "0", "-p", "no:cacheprovider", *tests]
    return subprocess.run(cmd, cwd=tree, env=env, stdout=log, stderr=subprocess.STDOUT).returncode


def run_named(workdir: Path) -> int:
    tree = workdir / "named"
    if tree.exists():
        shutil.rmtree(tree)
    _copy_tree(tree)
    missed = 0
    for m in NAMED:
        target = tree / m.path
        text = target.read_text("utf-8")
        if text.count(m.old) != 1:
            print(f"[{m.name}] cannot apply: {m.old!r} occurs {text.count(m.old)} times in {m.path}")
            missed += 1
            continue
        target.write_text(text.replace(m.old, m.new), "utf-8")
        t0 = time.perf_counter()
        with open(workdir / f"named-{re.sub(r'[^a-z0-9]+', '-', m.name.lower())}.log", "w") as log:
            rc = _pytest(tree, m.tests, log)
        target.write_text(text, "utf-8")
        caught = rc == 1  # tests ran and failed (not: collection error, usage error)
        missed += not caught
        print(f"{'caught' if caught else 'MISSED'}  {m.name:40s} ({time.perf_counter() - t0:5.1f} s, "
              f"pytest exit {rc}; {' '.join(m.tests)})", flush=True)
    print(f"{len(NAMED) - missed} of {len(NAMED)} named mutants caught")
    return 0 if missed == 0 else 1


# mutmut groups: the modules mutated and the tests that guard them (fast ones: mutmut runs, for
# each mutant, the tests that executed the mutated function)
GROUPS: dict[str, dict[str, list[str]]] = {
    "evaluation": {
        "mutate": ["src/ecoacc/evaluation/truth.py"],
        "tests": ["tests/evaluation", "tests/sim/test_counters_count.py", "tests/sim/test_summary.py",
                  "tests/sim/test_energy_oracles.py",
                  "tests/reliability/test_campaign_sumo.py::test_sumo_collision_reports_are_counted_once_per_contact_and_classified"],
    },
    "evaluation-metrics": {
        "mutate": ["src/ecoacc/evaluation/metrics.py"],
        "tests": ["tests/evaluation", "tests/sim/test_counters_count.py", "tests/sim/test_summary.py"],
    },
    "fallback": {
        "mutate": ["src/ecoacc/control/fallback.py"],
        "tests": ["tests/control/test_fallback_boundaries.py", "tests/control/test_braking_profile.py",
                  "tests/control/test_fallback.py",
                  "tests/reliability/test_fallback_chain.py"],
    },
    "signal-logic": {
        "mutate": ["src/ecoacc/control/signal_logic.py"],
        "tests": ["tests/control/test_signal_logic.py", "tests/control/test_fallback.py",
                  "tests/control/test_close_signals.py::test_a_red_is_held_until_green_margin_s_after_the_broadcast_green"],
    },
    "guard": {
        "mutate": ["src/ecoacc/control/guard.py"],
        "tests": ["tests/control/test_guard.py", "tests/reliability/test_faults.py",
                  "tests/reliability/test_fallback_chain.py"],
    },
    "loop": {
        "mutate": ["src/ecoacc/sim/loop.py"],
        "tests": ["tests/sim/test_loop_paths.py", "tests/sim/test_loop.py",
                  "tests/sim/test_counters_count.py", "tests/sim/test_energy_oracles.py",
                  "tests/sim/test_summary.py", "tests/reliability/test_fallback_chain.py",
                  "tests/reliability/test_faults.py", "tests/v2i/test_spat_log.py"],
    },
    "signal-windows": {
        "mutate": ["src/ecoacc/models/signals.py"],
        "tests": ["tests/models/test_signal_rules.py", "tests/models/test_signals.py",
                  "tests/planning/test_dp_reference.py",
                  "tests/sim/test_yellow_plan.py", "tests/envs/test_builtin.py"],
    },
    "controller": {
        "mutate": ["src/ecoacc/control/controller.py"],
        "tests": ["tests/control/test_controller_rules.py", "tests/control/test_comfort.py",
                  "tests/control/test_fallback.py", "tests/control/test_guard.py",
                  "tests/control/test_closed_loop.py", "tests/control/test_road_limits.py",
                  "tests/control/test_stop_line_rows.py", "tests/reliability/test_fallback_chain.py"],
    },
    "planner": {  # the DP planner's constraint handling: windows, ranges, the re-simulated check
        "mutate": ["src/ecoacc/planning/dp.py"],
        "tests": ["tests/planning/test_dp.py", "tests/planning/test_dp_reference.py",
                  "tests/planning/test_plan_energy.py", "tests/planning/test_trade_off.py",
                  "tests/planning/test_dp_edges.py"],
    },
    "mpc": {
        "mutate": ["src/ecoacc/control/mpc.py"],
        "tests": ["tests/control/test_mpc_rows.py", "tests/control/test_reference.py",
                  "tests/control/test_qp_layout.py",
                  "tests/control/test_stop_line_rows.py", "tests/control/test_comfort.py",
                  "tests/control/test_closed_loop.py", "tests/control/test_road_limits.py",
                  "tests/control/test_invariant_sets.py", "tests/control/test_mpc_slacks.py"],
    },
}


def _equivalent() -> set[str]:
    if not SURVIVORS_FILE.exists():
        return set()
    return set(re.findall(r"^- `([^`]+)`", SURVIVORS_FILE.read_text("utf-8"), flags=re.M))


def _all_mutants(tree: Path) -> list[str]:
    """Every mutant mutmut generated in ``tree`` (from its ``.meta`` files), in a stable order."""
    names: list[str] = []
    for meta in sorted((tree / "mutants").rglob("*.py.meta")):
        names.extend(json.loads(meta.read_text("utf-8")).get("exit_code_by_key", {}))
    return sorted(names)


def _wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson interval of a proportion ``k / n``."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * ((p * (1.0 - p) / n + z * z / (4 * n * n)) ** 0.5) / d
    return max(c - h, 0.0), min(c + h, 1.0)


def run_mutmut(workdir: Path, groups: list[str], min_score: float, json_out: Path | None,
               sample: int | None = None, seed: int = 0) -> int:
    mutmut = shutil.which("mutmut") or str(Path(sys.executable).with_name("mutmut"))
    if not Path(mutmut).exists():
        print("mutation: mutmut is not installed (pip install -e '.[mutation]')", file=sys.stderr)
        return 2
    equivalent = _equivalent()
    report, ok = {}, True
    for g in groups:
        spec = GROUPS[g]
        tree = workdir / f"mutmut-{g}"
        if tree.exists():
            shutil.rmtree(tree)
        _copy_tree(tree)
        cfg = tree / "pyproject.toml"
        text = re.sub(r"\n\[tool\.mutmut\].*?(?=\n\[|\Z)", "\n", cfg.read_text("utf-8"), flags=re.S)
        text += ("\n[tool.mutmut]\nsource_paths = [\"src/\"]\n"
                 f"only_mutate = {json.dumps(spec['mutate'])}\n"
                 "pytest_add_cli_args = [\"-n\", \"0\", \"-p\", \"no:cacheprovider\", \"-x\", \"-q\"]\n"
                 f"pytest_add_cli_args_test_selection = {json.dumps(spec['tests'])}\n"
                 "timeout_multiplier = 5.0\n")
        cfg.write_text(text, "utf-8")
        t0 = time.perf_counter()
        chosen: set[str] | None = None
        every: list[str] = []
        with open(workdir / f"mutmut-{g}.log", "w") as log:
            if sample is not None:
                # generate the mutants (a filter that matches none stops mutmut after that), then
                # run a seeded random sample of them
                subprocess.run([mutmut, "run", "__no_such_mutant__"], cwd=tree, stdout=log, stderr=subprocess.STDOUT)
                every = _all_mutants(tree)
                if len(every) > sample:
                    chosen = set(random.Random(f"{seed}:{g}").sample(every, sample))
            names = sorted(chosen) if chosen is not None else []
            subprocess.run([mutmut, "run", *names], cwd=tree, stdout=log, stderr=subprocess.STDOUT)
        out = subprocess.run([mutmut, "results", "--all", "true"], cwd=tree, capture_output=True, text=True).stdout
        rows = [ln.strip().rsplit(": ", 1) for ln in out.splitlines() if ": " in ln]
        if chosen is not None:
            rows = [r for r in rows if r[0] in chosen]
        counts: dict[str, int] = {}
        survivors = []
        for name, status in rows:
            if status == "survived" and name in equivalent:
                status = "equivalent"
            counts[status] = counts.get(status, 0) + 1
            if status in ("survived", "no tests"):
                survivors.append(name)
        total = sum(counts.values())
        killed = counts.get("killed", 0) + counts.get("timeout", 0)
        denom = total - counts.get("equivalent", 0)
        score = killed / denom if denom else 1.0
        ok &= score >= min_score
        lo, hi = _wilson(killed, denom)
        report[g] = {"modules": spec["mutate"], "counts": counts, "score": score, "survivors": survivors,
                     "wall_s": time.perf_counter() - t0,
                     "sampled": None if chosen is None else {"of": len(every), "seed": seed,
                                                             "score_95ci": [lo, hi]}}
        note = "" if chosen is None else (f"  (a random {len(chosen)} of {len(every)}: "
                                          f"95 % {100 * lo:.1f}-{100 * hi:.1f} %)")
        print(f"{g:20s} {total:5d} mutants  " + "  ".join(f"{k} {v}" for k, v in sorted(counts.items()))
              + f"  score {100 * score:.1f} %{note}  ({time.perf_counter() - t0:.0f} s)", flush=True)
    if json_out is not None:
        json_out.write_text(json.dumps(report, indent=1), "utf-8")
    return 0 if ok else 1


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    sub.add_parser("named", help="the hand-written mutants of the safety and energy figures")
    mm = sub.add_parser("mutmut", help="mutmut over the named groups")
    mm.add_argument("groups", nargs="*", default=list(GROUPS), help=f"of: {', '.join(GROUPS)} (default: all)")
    mm.add_argument("--min-score", type=float, default=0.0, help="fail below this score (0-1)")
    mm.add_argument("--json", type=Path, default=None, help="write the counts and survivors here")
    mm.add_argument("--sample", type=int, default=None, metavar="N",
                    help="in a group of more than N mutants run a random N of them (the score with its 95 %% interval)")
    mm.add_argument("--seed", type=int, default=0, help="seed of --sample (default 0)")
    p.add_argument("--workdir", type=Path, default=None, help="scratch folder (default: a temporary one)")
    args = p.parse_args(argv)
    if args.what == "mutmut":
        bad = [g for g in args.groups if g not in GROUPS]
        if bad:
            print(f"mutation: group {bad[0]!r}: allowed: {', '.join(GROUPS)}", file=sys.stderr)
            return 2
        if args.sample is not None and args.sample < 1:
            print(f"mutation: --sample {args.sample}: allowed: an integer >= 1", file=sys.stderr)
            return 2
        if not 0.0 <= args.min_score <= 1.0:
            print(f"mutation: --min-score {args.min_score}: allowed: a number in [0, 1]", file=sys.stderr)
            return 2
    tmp = None
    if args.workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="ecoacc-mutation-")
        workdir = Path(tmp.name)
    else:
        workdir = args.workdir
        workdir.mkdir(parents=True, exist_ok=True)
    try:
        if args.what == "named":
            return run_named(workdir)
        return run_mutmut(workdir, args.groups, args.min_score, args.json, args.sample, args.seed)
    finally:
        if tmp is not None:
            tmp.cleanup()


if __name__ == "__main__":
    sys.exit(main())
