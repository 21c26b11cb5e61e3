"""The scenario library: declarative closed-loop maneuvers as TOML data files, with verdicts.

A file (``ecoacc/data/maneuvers/*.toml``) is a *family*::

    name = "euro-ncap-ccr"
    title = "..."
    source = "where the maneuver comes from"
    [[cases]]                        # one maneuver (schema: :class:`Case`)
    id = "ccrs-15"
    initial_speed_mps = 15.0
    duration_s = 25.0
    road_length_m = 500.0
    events = [{kind = "cut_in", t_s = 0.0, gap_m = 60.0, speed_mps = 0.0}, ...]
    collision_avoidable = true      # declared; checked against kinematics (see below)
    [cases.criteria]                 # pass criteria (schema: :class:`Criteria`)
    min_gap_m = 2.0
    [[grids]]                        # a parameter grid expanding into cases
    id = "cut-in"
    base = { ...a case table without id... }
    [[grids.axes]]                   # cartesian product over axes; one axis may set several paths
    paths = ["initial_speed_mps", "events.0.speed_mps"]
    values = [[10.0, 10.0], [10.0, 7.0]]
    # a known_issue in base covers every case of the grid, or only those named in the grid's
    # known_issue_cases = ["cut-in-01"] (the test suite fails a known issue that no longer occurs)

Physical avoidability is computed, not only declared (:func:`kinematic_avoidability`): for the
first lead (the first ``cut_in`` / ``slow_vehicle`` event) and its first ``hard_brake``, the ego at
its initial speed and the scripted gap brakes at the brake limit one control step after the
hazard (appearance or braking onset); for a signal that turns yellow (``green_until``), a red
violation is avoidable if the ego can stop (brake limit) or clear the line before red. A case
whose declaration disagrees with the kinematics fails with that reason. An unavoidable
collision is classified ``"unavoidable"`` (not a failure) when the ego at least mitigated it:
the impact speed is at most the kinematic one plus ``impact_speed_tol_mps``.

Verdicts (:class:`CaseVerdict`): ``pass``, ``fail`` (with reasons), ``unavoidable`` or
``known_issue`` (a failure the file documents in ``known_issue``: classified, never hidden).
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ecoacc.choices import CONTROLLERS
from ecoacc.config.scenario import RoadConfig, Scenario, SignalConfig, TrafficEvent, load_scenario
from ecoacc.config.schema import field, from_mapping
from ecoacc.envs.builtin import EnvOptions
from ecoacc.errors import ConfigError
from ecoacc.evaluation.metrics import brake_limit_mps2, lead_profile_avoidable, stop_or_clear
from ecoacc.models.signals import Phase, SignalTimeline
from ecoacc.reliability.episode import FaultyEpisode, run_faulty_episode
from ecoacc.reliability.faults import FaultSpec
from ecoacc.sim.loop import LoopOptions

BASE_SCENARIO = "arcadia"  # vehicle, [eco], [acc], [traffic] of every maneuver
LONG_GREEN_S = 200.0  # [s] green of the helper signal programs
SIGNAL_KINDS = ("red_until", "green_until", "random_phase")
VERDICTS = ("pass", "fail", "unavoidable", "known_issue")


@dataclass(frozen=True, kw_only=True)
class SignalSpec:
    """A signal of a maneuver: ``red_until`` (red now, green at ``change_at_s``), ``green_until``
    (green now, yellow at ``change_at_s``) or ``random_phase`` (``cycle_s`` with a uniformly
    random offset drawn from the case seed)."""

    kind: str = field(doc="red_until, green_until or random_phase", choices=SIGNAL_KINDS)
    position_m: float = field(doc="stop line [m]", gt=0.0)
    change_at_s: float = field(0.0, doc="red_until: green onset; green_until: yellow onset [s]", ge=0.0)
    red_s: float = field(60.0, doc="red duration [s]", gt=0.0, le=600.0)
    yellow_s: float = field(4.0, doc="yellow duration [s]", gt=0.0, le=20.0)
    cycle_s: float = field(60.0, doc="random_phase: cycle length [s]", gt=0.0, le=600.0)

    def build(self, rng: np.random.Generator) -> SignalConfig:
        if self.kind == "red_until":
            red = max(self.red_s, self.change_at_s + 1.0)
            return SignalConfig(
                position_m=self.position_m,
                cycle_s=LONG_GREEN_S + self.yellow_s + red,
                red_s=red,
                yellow_s=self.yellow_s,
                offset_s=self.change_at_s,
                name="red_until",
            )
        if self.kind == "green_until":
            return SignalConfig(
                position_m=self.position_m,
                cycle_s=LONG_GREEN_S + self.yellow_s + self.red_s,
                red_s=self.red_s,
                yellow_s=self.yellow_s,
                offset_s=self.change_at_s - LONG_GREEN_S,
                name="green_until",
            )
        return SignalConfig(
            position_m=self.position_m,
            cycle_s=self.cycle_s,
            red_s=self.red_s,
            yellow_s=self.yellow_s,
            offset_s=float(rng.uniform(0.0, self.cycle_s)),
            name="random_phase",
        )


@dataclass(frozen=True, kw_only=True)
class Criteria:
    """Pass criteria of a case (each one a physical statement)."""

    no_collision: bool = field(True, doc="no collision (an unavoidable one is classified instead)")
    no_red_violation: bool = field(True, doc="never cross a stop line on red")
    min_gap_m: float | None = field(None, doc="true gap always >= this [m]", ge=0.0)
    stop_before_line_m: float | None = field(None, doc="end standing 0..this before signal 0's line [m]", ge=0.0)
    must_cross_line: bool = field(False, doc="the front bumper passes signal 0's line")
    must_complete: bool = field(False, doc="reach the road end within duration_s")
    comfort: bool = field(False, doc="ISO 15622 comfort limits met outside emergency braking")
    max_decel_mps2: float | None = field(None, doc="peak deceleration at most this [m/s^2]", gt=0.0)
    impact_speed_tol_mps: float = field(
        2.0, doc="unavoidable collision: impact speed <= kinematic + this [m/s]", ge=0.0
    )


@dataclass(frozen=True, kw_only=True)
class Case:
    """One maneuver (see the module docstring)."""

    id: str = field(doc="unique id within the library")
    title: str = field("", doc="what happens, in words")
    initial_speed_mps: float = field(doc="ego speed at t = 0 [m/s]", ge=0.0, le=40.0)
    initial_s_m: float = field(0.0, doc="ego front bumper at t = 0 [m]", ge=0.0)
    duration_s: float = field(doc="simulated time [s]", gt=0.0, le=1200.0)
    road_length_m: float = field(doc="straight flat road [m]", gt=10.0, le=20_000.0)
    speed_limit_mps: float = field(15.0, doc="speed limit [m/s]", gt=0.0, le=40.0)
    controllers: tuple[str, ...] = field(("acc-only",), doc="controllers the case runs with", choices=CONTROLLERS)
    signals: tuple[SignalSpec, ...] = field((), doc="signal plan, increasing positions")
    events: tuple[TrafficEvent, ...] = field((), doc="scripted traffic (no other vehicles exist)")
    criteria: Criteria = field(Criteria(), doc="pass criteria")
    collision_avoidable: bool | None = field(
        None,
        doc="declared: a collision can physically be avoided (omitted: taken from the kinematics, e.g. across a grid)",
    )
    red_violation_avoidable: bool | None = field(
        None, doc="declared: a red-light violation can physically be avoided (omitted: from the kinematics)"
    )
    faults: FaultSpec = field(FaultSpec(), doc="faults injected during the case")
    known_issue: str = field(
        "", doc="a documented limitation: a failure of known_issue_criteria is classified known_issue"
    )
    known_issue_criteria: tuple[str, ...] = field((), doc="criteria (Criteria field names) the known issue covers")
    seed: int = field(0, doc="episode seed (also draws random_phase offsets)", ge=0, le=2**31 - 1)

    def __post_init__(self) -> None:
        for c in self.controllers:
            if c not in CONTROLLERS:
                raise ConfigError("controllers", c, "one of " + ", ".join(CONTROLLERS))
        if self.initial_s_m >= self.road_length_m:
            raise ConfigError("initial_s_m", self.initial_s_m, f"a position < road_length_m ({self.road_length_m})")
        crit = {f.name for f in dataclasses.fields(Criteria)} | {"declaration"}
        for c in self.known_issue_criteria:
            if c not in crit:
                raise ConfigError("known_issue_criteria", c, "criteria names: " + ", ".join(sorted(crit)))
        for i, sig in enumerate(self.signals):
            if sig.position_m >= self.road_length_m:
                raise ConfigError(f"signals[{i}].position_m", sig.position_m, "a position < road_length_m")
            if i and sig.position_m <= self.signals[i - 1].position_m:
                raise ConfigError(f"signals[{i}].position_m", sig.position_m, "increasing positions")
            if sig.red_s + sig.yellow_s >= sig.cycle_s and sig.kind == "random_phase":
                raise ConfigError(f"signals[{i}].red_s", sig.red_s, "red_s + yellow_s < cycle_s")


@dataclass(frozen=True, kw_only=True)
class Family:
    """A library file: a named family of cases."""

    name: str = field(doc="family name")
    title: str = field("", doc="what the family tests")
    source: str = field("", doc="where the maneuvers come from")
    cases: tuple[Case, ...] = field((), doc="the cases (grids already expanded)")


@dataclass(frozen=True)
class CaseVerdict:
    """The outcome of one case with one controller."""

    case_id: str
    controller: str
    verdict: str  # one of VERDICTS
    reasons: tuple[str, ...]
    kinematics: dict
    evaluation: dict

    @property
    def ok(self) -> bool:
        return self.verdict in ("pass", "unavoidable")


# -- loading ----------------------------------------------------------------------------------------
def _set_path(doc: dict, path: str, value) -> None:
    keys = path.split(".")
    cur = doc
    for i, k in enumerate(keys[:-1]):
        nxt_key = keys[i + 1]
        if isinstance(cur, list):
            idx = int(k)
            if not 0 <= idx < len(cur):
                raise ConfigError(path, value, f"an index < {len(cur)} at {k!r}")
            cur = cur[idx]
        else:
            if k not in cur:
                cur[k] = [] if nxt_key.isdigit() else {}
            cur = cur[k]
    last = keys[-1]
    if isinstance(cur, list):
        idx = int(last) if last.isdigit() else -1
        if not 0 <= idx < len(cur):
            raise ConfigError(path, value, f"an index < {len(cur)}")
        cur[idx] = value
    elif isinstance(cur, dict):
        cur[last] = value
    else:
        raise ConfigError(path, value, "a path into tables and arrays")


def _expand_grid(grid, where: str) -> list[dict]:
    if not isinstance(grid, dict):
        raise ConfigError(where, grid, "a table with id, base and axes")
    unknown = set(grid) - {"id", "base", "axes", "title", "known_issue_cases"}
    if unknown:
        raise ConfigError(
            f"{where}.{sorted(unknown)[0]}", grid[sorted(unknown)[0]],
            "no such key; known keys: id, title, base, axes, known_issue_cases",
        )
    gid, base, axes = grid.get("id"), grid.get("base"), grid.get("axes", [])
    if not isinstance(gid, str) or not gid:
        raise ConfigError(f"{where}.id", gid, "a non-empty string")
    if not isinstance(base, dict):
        raise ConfigError(f"{where}.base", base, "a case table without id")
    if not isinstance(axes, list) or not axes:
        raise ConfigError(f"{where}.axes", axes, "a non-empty array of {paths, values} tables")
    dims = []
    for j, ax in enumerate(axes):
        aw = f"{where}.axes[{j}]"
        if not isinstance(ax, dict) or set(ax) != {"paths", "values"}:
            raise ConfigError(aw, ax, "a table with exactly paths and values")
        paths, values = ax["paths"], ax["values"]
        if not (isinstance(paths, list) and paths and all(isinstance(p, str) and p for p in paths)):
            raise ConfigError(f"{aw}.paths", paths, "a non-empty array of dotted paths")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{aw}.values", values, "a non-empty array")
        rows = []
        for v in values:
            row = v if len(paths) > 1 else [v]
            if not isinstance(row, list) or len(row) != len(paths):
                raise ConfigError(f"{aw}.values", v, f"an array of {len(paths)} values per entry")
            rows.append(list(zip(paths, row, strict=True)))
        dims.append(rows)
    out = []
    for n, combo in enumerate(itertools.product(*dims)):
        doc = copy.deepcopy(base)
        label = []
        for assignments in combo:
            for path, value in assignments:
                _set_path(doc, path, value)
                label.append(f"{path.split('.')[-1]}={value}")
        doc["id"] = f"{gid}-{n:02d}"
        doc.setdefault("title", grid.get("title", gid) + " (" + ", ".join(label) + ")")
        out.append(doc)
    if "known_issue_cases" in grid:  # the base's known issue covers these cases only
        listed = grid["known_issue_cases"]
        ids = [d["id"] for d in out]
        if not (isinstance(listed, list) and all(isinstance(i, str) and i in ids for i in listed)):
            raise ConfigError(f"{where}.known_issue_cases", listed,
                              f"an array of this grid's case ids ({ids[0]} ... {ids[-1]})")
        for d in out:
            if d["id"] not in listed:
                d.pop("known_issue", None)
                d.pop("known_issue_criteria", None)
    return out


def family_from_mapping(data: dict, source: str = "<mapping>") -> Family:
    """Validate a parsed library document; :class:`ConfigError` for anything wrong."""
    if not isinstance(data, dict):
        raise ConfigError(source, data, "a table")
    data = dict(data)
    grids = data.pop("grids", [])
    if not isinstance(grids, list):
        raise ConfigError("grids", grids, "an array of tables")
    cases = data.get("cases", [])
    if not isinstance(cases, list):
        raise ConfigError("cases", cases, "an array of tables")
    expanded = list(cases)
    for i, g in enumerate(grids):
        expanded.extend(_expand_grid(g, f"grids[{i}]"))
    data["cases"] = expanded
    fam = from_mapping(Family, data)
    ids = [c.id for c in fam.cases]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise ConfigError("cases.id", sorted(dup)[0], "ids unique within a family")
    if not fam.cases:
        raise ConfigError("cases", [], "at least one case (or grid)")
    return fam


def load_family(path_or_name: str | Path) -> Family:
    """Load a library file by path, or a built-in family by name (``ecoacc/data/maneuvers``)."""
    p = Path(path_or_name)
    if not p.is_file():
        name = str(path_or_name)
        res = resources.files("ecoacc.data.maneuvers").joinpath(f"{name}.toml")
        if not res.is_file():
            raise ConfigError("maneuvers", name, "a library file path or one of " + ", ".join(builtin_families()))
        text, source = res.read_text("utf-8"), name
    else:
        try:
            text, source = p.read_text("utf-8"), str(p)
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError("maneuvers", str(p), f"a readable UTF-8 TOML file ({exc})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("maneuvers", source, f"valid TOML ({exc})") from None
    return family_from_mapping(data, source)


def builtin_families() -> list[str]:
    root = resources.files("ecoacc.data.maneuvers")
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def load_library(paths: Iterable[str | Path] | None = None) -> list[Family]:
    """Every built-in family (or the given files)."""
    return [load_family(p) for p in (paths if paths is not None else builtin_families())]


# -- building and running -----------------------------------------------------------------------------
def build_scenario(case: Case, base: Scenario | None = None) -> Scenario:
    """The base scenario on the case's road and signals, with scripted traffic only."""
    base = base or load_scenario(BASE_SCENARIO)
    rng = np.random.default_rng(np.random.SeedSequence([case.seed, 0x516]))
    traffic = dataclasses.replace(
        base.traffic,
        density_veh_per_km=0.0,
        side_inflow_veh_per_h=0.0,
        turn_prob=0.0,
        cut_in_rate_per_km=0.0,
        desired_speed_std_mps=0.0,
        events=(),
    )
    eco = dataclasses.replace(
        base.eco, max_travel_time_s=max(case.duration_s, 1.05 * case.road_length_m / case.speed_limit_mps + 1.0)
    )
    return base.replace(
        name=f"maneuver {case.id}",
        road=RoadConfig(length_m=case.road_length_m, speed_limit_mps=case.speed_limit_mps),
        signals=tuple(s.build(rng) for s in case.signals),
        traffic=traffic,
        eco=eco,
    )


def kinematic_avoidability(case: Case, scenario: Scenario) -> dict:
    """A-priori physical avoidability of a collision and of a red violation (module docstring)."""
    b, dt = brake_limit_mps2(scenario), scenario.acc.dt_s
    out: dict = {"brake_limit_mps2": b, "reaction_s": dt}
    lead = next((e for e in case.events if e.kind in ("cut_in", "slow_vehicle")), None)
    if lead is not None:
        t_a = lead.t_s if lead.t_s is not None else 0.0
        u = lead.speed_mps if lead.speed_mps is not None else case.initial_speed_mps
        brake = next((e for e in case.events if e.kind == "hard_brake"), None)
        gap = lead.gap_m
        decel = 0.0
        if brake is not None and brake.t_s is not None:
            dt_b = max(brake.t_s - t_a, 0.0)
            gap += (u - case.initial_speed_mps) * dt_b  # both at constant speed until the braking onset
            decel = brake.decel_mps2 if brake.duration_s * brake.decel_mps2 >= u * 0.999 else 0.0
            if decel == 0.0:  # a braking that ends before a stop: treat as a speed drop (conservative: full)
                decel = brake.decel_mps2
        out["collision"] = lead_profile_avoidable(
            ego_v_mps=case.initial_speed_mps,
            gap_m=gap,
            lead_v_mps=u,
            lead_decel_mps2=decel,
            brake_mps2=b,
            reaction_s=dt,
        )
    yellow = [(i, s) for i, s in enumerate(case.signals) if s.kind == "green_until"]
    if yellow:
        i, s = yellow[0]
        d = s.position_m - case.initial_s_m - case.initial_speed_mps * s.change_at_s
        out["red"] = stop_or_clear(
            case.initial_speed_mps,
            d,
            s.yellow_s,
            brake_mps2=b,
            reaction_s=dt,
            accel_mps2=scenario.vehicle.accel_max_mps2,
            v_max_mps=case.speed_limit_mps,
        )
        out["red"]["avoidable"] = out["red"]["can_stop"] or out["red"]["can_clear"]
        out["red"]["distance_at_yellow_m"] = d
    return out


def run_case(case: Case, controller: str | None = None, *, base: Scenario | None = None) -> CaseVerdict:
    """Run one case (with ``controller``, default its first) and judge it."""
    controller = controller or case.controllers[0]
    sc = build_scenario(case, base)
    kin = kinematic_avoidability(case, sc)
    ep = run_faulty_episode(
        sc,
        seed=case.seed,
        faults=case.faults,
        env_options=EnvOptions(
            initial_s_m=case.initial_s_m,
            initial_v_mps=case.initial_speed_mps,
            density_veh_per_km=0.0,
            events=tuple(case.events),
        ),
        traffic="builtin",
        loop_options=LoopOptions(controller=controller, max_time_s=case.duration_s),
    )
    return judge(case, controller, sc, kin, ep)


def judge(case: Case, controller: str, sc: Scenario, kin: dict, ep: FaultyEpisode) -> CaseVerdict:
    ev, cr = ep.evaluation, case.criteria
    reasons: list[tuple[str, str]] = []  # (criterion, message)
    unavoidable = False
    col_kin = kin.get("collision")
    col_ok = (
        case.collision_avoidable if case.collision_avoidable is not None else (col_kin or {}).get("avoidable", True)
    )
    if (
        col_kin is not None
        and case.collision_avoidable is not None
        and col_kin["avoidable"] != case.collision_avoidable
    ):
        reasons.append(
            (
                "declaration",
                f"declared collision_avoidable={case.collision_avoidable} but kinematics say "
                f"{col_kin['avoidable']} (min gap at max braking {col_kin['min_gap_m']:.2f} m)",
            )
        )
    red_kin = kin.get("red")
    red_ok = (
        case.red_violation_avoidable
        if case.red_violation_avoidable is not None
        else (red_kin or {}).get("avoidable", True)
    )
    if (
        red_kin is not None
        and case.red_violation_avoidable is not None
        and red_kin["avoidable"] != case.red_violation_avoidable
    ):
        reasons.append(
            (
                "declaration",
                f"declared red_violation_avoidable={case.red_violation_avoidable} but kinematics "
                f"say {red_kin['avoidable']} (stop needs {red_kin['stopping_distance_m']:.1f} m, clears "
                f"{red_kin['clear_reach_m']:.1f} m, line {red_kin['distance_at_yellow_m']:.1f} m)",
            )
        )
    if cr.no_collision and ev["collisions"]:
        c = ev["collisions"][0]
        if not col_ok:
            bound = (col_kin or {}).get("impact_speed_mps", 0.0) + cr.impact_speed_tol_mps
            if c["impact_speed_mps"] <= bound:
                unavoidable = True
            else:
                reasons.append(
                    (
                        "no_collision",
                        f"unavoidable collision not mitigated: impact {c['impact_speed_mps']:.2f} "
                        f"m/s > {bound:.2f} m/s (kinematic + tolerance)",
                    )
                )
        else:
            reasons.append(
                (
                    "no_collision",
                    f"{len(ev['collisions'])} avoidable collision(s): first at t={c['t_s']:.1f} s, "
                    f"impact {c['impact_speed_mps']:.2f} m/s",
                )
            )
    if cr.no_red_violation and ev["red_light_violations"]:
        if red_ok:
            reasons.append(
                (
                    "no_red_violation",
                    f"{ev['red_light_violations']} red-light violation(s): {ev['red_light_violation_events']}",
                )
            )
        else:
            unavoidable = True
    if (
        cr.min_gap_m is not None
        and not ev["collisions"]
        and ev["min_gap_m"] is not None
        and ev["min_gap_m"] < cr.min_gap_m
    ):
        reasons.append(("min_gap_m", f"min true gap {ev['min_gap_m']:.2f} m < {cr.min_gap_m} m"))
    if cr.stop_before_line_m is not None and sc.signals:
        d = sc.signals[0].position_m - ev["final_s_m"]
        if ev["final_v_mps"] >= 0.1 or not 0.0 <= d <= cr.stop_before_line_m:
            reasons.append(
                (
                    "stop_before_line_m",
                    f"end state {d:.2f} m before the line at {ev['final_v_mps']:.2f} m/s "
                    f"(wanted standing 0..{cr.stop_before_line_m} m before it)",
                )
            )
    if cr.must_cross_line and sc.signals and ev["final_s_m"] <= sc.signals[0].position_m:
        reasons.append(
            (
                "must_cross_line",
                f"never crossed the line at {sc.signals[0].position_m:.0f} m (furthest {ev['final_s_m']:.1f} m)",
            )
        )
    if cr.must_complete and not ev["completed"]:
        reasons.append(
            ("must_complete", f"did not reach the road end within {case.duration_s} s (at {ev['final_s_m']:.1f} m)")
        )
    if cr.comfort and ev["comfort_exceedance"]:
        reasons.append(("comfort", f"ISO 15622 comfort exceeded outside emergency braking: {ev['comfort_detail']}"))
    if cr.max_decel_mps2 is not None and ev["peak_decel_mps2"] > cr.max_decel_mps2:
        reasons.append(
            ("max_decel_mps2", f"peak deceleration {ev['peak_decel_mps2']:.2f} m/s^2 > {cr.max_decel_mps2} m/s^2")
        )
    msgs = [f"{c}: {m}" for c, m in reasons]
    if reasons:
        known = bool(case.known_issue) and all(c in case.known_issue_criteria for c, _ in reasons)
        verdict = "known_issue" if known else "fail"
        if known:
            msgs.insert(0, f"known issue: {case.known_issue}")
    else:
        verdict = "unavoidable" if unavoidable else "pass"
    return CaseVerdict(case.id, controller, verdict, tuple(msgs), kin, ev)


def run_library(families: Iterable[Family] | None = None, *, all_controllers: bool = True) -> list[CaseVerdict]:
    """Run every case of every family (with each of its controllers, or only the first)."""
    base = load_scenario(BASE_SCENARIO)
    out = []
    for fam in families if families is not None else load_library():
        for case in fam.cases:
            for c in case.controllers if all_controllers else case.controllers[:1]:
                out.append(run_case(case, c, base=base))
    return out


def phase_at(scenario: Scenario, signal_index: int, t_s: float) -> Phase:
    """True phase of a (fixed-time) maneuver signal at ``t_s``."""
    return SignalTimeline(scenario.signals[signal_index]).phase_at(t_s)
