"""Built-in single-lane traffic: the ACC model (enhanced IDM) of Kesting, Treiber, Helbing 2010.

Car-following model (Kesting et al., Phil. Trans. R. Soc. A 368:4585, 2010, eq. 2.2-2.8)
----------------------------------------------------------------------------------------
With gap ``s``, speed ``v``, approach rate ``dv = v - v_l`` and leader acceleration ``a_l``:

    s*(v, dv) = s0 + max(0, v T + v dv / (2 sqrt(a b)))                      (IDM, eq. 2.2)
    z = s* / s
    a_free = a (1 - (v/v0)^delta)                  if v <= v0
           = -b (1 - (v0/v)^(a delta / b))         otherwise                (eq. 2.5)
    IIDM:  v <= v0:  a (1 - z^2)  if z >= 1  else  a_free (1 - z^(2 a / a_free))
           v >  v0:  a_free + a (1 - z^2)  if z >= 1  else  a_free        (eq. 2.6)
    CAH:   a~_l = min(a_l, a)
           v^2 a~_l / (v_l^2 - 2 s a~_l)      if v_l (v - v_l) <= -2 s a~_l
           a~_l - (v - v_l)^2 H(v - v_l) / (2 s)   otherwise                (eq. 2.3-2.4)
    ACC:   a_IIDM                                   if a_IIDM >= a_CAH
           (1 - c) a_IIDM + c (a_CAH + b tanh((a_IIDM - a_CAH) / b))  otherwise   (eq. 2.7)

The IIDM's equilibrium gap is exactly ``s0 + v T`` for ``v < v0`` (the property that motivated
it), which the traffic-model tests check.

Signals and queues
------------------
A red stop line, or a yellow one the vehicle can still stop for at the comfortable deceleration
``b`` (``v^2 / (2 d) <= b``), is a stopped virtual obstacle at the stop line (openpilot's "a red
light is a stopped obstacle"). A vehicle that decides to go on yellow stays committed until it
has crossed. A vehicle standing still (``v < V_STOPPED_MPS``) whose leader (or the stop line)
no longer blocks it waits ``startup_delay_s`` before it moves off, so queues discharge with the
usual start-up wave. Each vehicle crossing a stop line turns off with probability
``turn_prob``; vehicles enter from the side streets just past each stop line ahead of the ego
with a Poisson rate ``side_inflow_veh_per_h`` whenever the gap allows it.

The state of all vehicles is one ``(n, N_COLS)`` array sorted by position (single lane, no
overtaking). :func:`iidm_accel`, :func:`cah_accel` and :func:`acc_accel` are the vectorised
reference of the model; the step itself runs in a numba kernel (``_move_kernel``, compiled once
and cached on disk) with their scalar twin ``_acc_scalar``, which a test checks against them.
Vehicles are updated simultaneously with the ballistic scheme of Treiber & Kanagaraj (2015).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ecoacc.config.scenario import TrafficConfig
from ecoacc.jit_cache import notice_once, register_kernels
from ecoacc.models.signals import Phase
from ecoacc.units import M_PER_KM, S_PER_H

V_STOPPED_MPS = 0.05  # [m/s] below this a vehicle counts as standing (start-up delay applies)
JAM_SLACK_M = 3.0  # [m] a standing leader closer than s0 + this still blocks the follower
MIN_MODEL_GAP_M = (
    0.01  # [m] gaps are floored here before dividing (collisions are reported elsewhere)
)
EXIT_MARGIN_M = (
    300.0  # [m] vehicles are removed this far past the road end (radar needs a lead there)
)
FREE_ROAD_GAP_M = 1e9  # [m] gap used for a vehicle with nobody ahead
MIN_SPEED_DIV_MPS = 1e-6  # [m/s] speed floor before dividing by it
MIN_FREE_ACCEL_MPS2 = 1e-9  # [m/s^2] floor of a_free in the IIDM exponent 2a / a_free
MIN_DESIRED_SPEED_MPS = 2.0  # [m/s] floor of drawn desired speeds
INITIAL_GAP_MIN_M = 5.0  # [m] minimum bumper-to-bumper gap of the initial placement
TIME_EPS_S = 1e-9  # [s] tolerance on time comparisons
MAX_PENDING_ENTRIES = 5  # [veh] side-street vehicles waiting to enter, per intersection

# columns of the state array
X, V, A, V0, LEN, GO_T, COMMIT, BRAKE_UNTIL, BRAKE_DECEL, VID = range(10)
N_COLS = 10
NO_SIGNAL = -1.0  # COMMIT value: not committed to any stop line
PHASE_YELLOW = int(Phase.YELLOW)  # plain ints for the compiled kernel
PHASE_RED = int(Phase.RED)


def iidm_accel(cfg: TrafficConfig, v, v0, gap, dv):
    """IIDM acceleration [m/s^2] (Kesting et al. 2010, eq. 2.2, 2.5-2.6), vectorised over arrays."""
    a, b, delta = cfg.accel_mps2, cfg.comfort_decel_mps2, cfg.accel_exponent
    s_star = cfg.min_gap_m + np.maximum(
        0.0, v * (cfg.time_headway_s + dv / (2.0 * math.sqrt(a * b)))
    )
    z = s_star / np.maximum(gap, MIN_MODEL_GAP_M)
    below = v <= v0
    interact = a * (1.0 - z * z)
    big_z = z >= 1.0
    ratio = v / v0
    ratio_pow = (ratio * ratio) ** 2 if delta == 4.0 else ratio**delta  # delta = 4: no pow()
    a_free_low = a * (1.0 - ratio_pow)
    if below.all():  # the usual case: nobody above its desired speed
        # z < 1: a_free (1 - z^(2a / a_free)); its limit for a_free -> 0+ is 0 (the clips keep
        # the unused branch finite, without warnings)
        expo = 2.0 * a / np.maximum(a_free_low, MIN_FREE_ACCEL_MPS2)
        low = a_free_low * (1.0 - np.minimum(z, 1.0) ** expo)
        return np.where(big_z, interact, low)
    a_free = np.where(
        below,
        a_free_low,
        -b * (1.0 - np.minimum(v0 / np.maximum(v, MIN_SPEED_DIV_MPS), 1.0) ** (a * delta / b)),
    )
    expo = 2.0 * a / np.maximum(a_free, MIN_FREE_ACCEL_MPS2)
    low = a_free * (1.0 - np.minimum(z, 1.0) ** expo)
    return np.where(
        below, np.where(big_z, interact, low), np.where(big_z, a_free + interact, a_free)
    )


def cah_accel(cfg: TrafficConfig, v, v_lead, a_lead, gap):
    """Constant-acceleration-heuristic acceleration [m/s^2] (Kesting et al. 2010, eq. 2.3-2.4)."""
    a_eff = np.minimum(a_lead, cfg.accel_mps2)
    s = np.maximum(gap, MIN_MODEL_GAP_M)
    # strict '<' (as in Treiber's reference code): for a standing leader (a~_l = 0) the second
    # branch gives the kinematic -v^2 / (2 s), the limit of the first one; under the strict
    # condition the first branch's denominator is > 0 for v >= 0
    cond = v_lead * (v - v_lead) < -2.0 * s * a_eff
    first = v * v * a_eff / np.where(cond, v_lead * v_lead - 2.0 * s * a_eff, 1.0)
    dv_pos = np.maximum(v - v_lead, 0.0)
    return np.where(cond, first, a_eff - dv_pos * dv_pos / (2.0 * s))


def acc_accel(cfg: TrafficConfig, v, v0, gap, v_lead, a_lead):
    """ACC-model acceleration [m/s^2]: IIDM blended with CAH by the coolness c (eq. 2.7)."""
    a_iidm = iidm_accel(cfg, v, v0, gap, v - v_lead)
    a_cah = cah_accel(cfg, v, v_lead, a_lead, gap)
    c, b = cfg.coolness, cfg.comfort_decel_mps2
    blend = (1.0 - c) * a_iidm + c * (a_cah + b * np.tanh((a_iidm - a_cah) / b))
    return np.where(a_iidm >= a_cah, a_iidm, blend)


def free_accel(cfg: TrafficConfig, v: float, v0: float) -> float:
    """Free-road acceleration [m/s^2] of the IIDM (eq. 2.5), scalar."""
    a, b, delta = cfg.accel_mps2, cfg.comfort_decel_mps2, cfg.accel_exponent
    if v <= v0:
        return a * (1.0 - (v / v0) ** delta)
    return -b * (1.0 - (v0 / v) ** (a * delta / b))


def equilibrium_gap_m(cfg: TrafficConfig, v_mps: float) -> float:
    """Equilibrium gap of the IIDM at speed ``v_mps`` below the desired speed: ``s0 + v T`` [m]."""
    return cfg.min_gap_m + v_mps * cfg.time_headway_s


@dataclass(frozen=True)
class TrafficSnapshot:
    """Read-only copy of the traffic state (front-bumper positions ascending)."""

    x_m: np.ndarray  # front-bumper positions [m]
    v_mps: np.ndarray  # speeds [m/s]
    a_mps2: np.ndarray  # accelerations over the last step [m/s^2]
    length_m: np.ndarray  # vehicle lengths [m]
    desired_v_mps: np.ndarray  # desired speeds [m/s]
    vehicle_id: np.ndarray  # stable integer ids

    def gaps_m(self) -> np.ndarray:
        """Bumper-to-bumper gaps between consecutive vehicles (n - 1,)."""
        return (self.x_m[1:] - self.length_m[1:]) - self.x_m[:-1]


class CorridorTraffic:
    """Single-lane traffic on a corridor with stop lines.

    Parameters
    ----------
    config : TrafficConfig
        Model parameters, inflow and turning rates.
    stop_lines_m : sequence of float
        Stop-line positions, increasing [m].
    road_end_m : float
        Road length; vehicles are removed ``EXIT_MARGIN_M`` beyond it.
    rng : numpy.random.Generator
        The only source of randomness (desired speeds, entries, turns).
    """

    def __init__(
        self, config: TrafficConfig, stop_lines_m, road_end_m: float, rng: np.random.Generator
    ) -> None:
        notice_once()  # the kernels below compile on a first run: say so once
        self.config = config
        self._stops = np.asarray(stop_lines_m, dtype=float)
        self._road_end_m = float(road_end_m)
        self._rng = rng
        self._state = np.empty((0, N_COLS))
        self._next_id = 0
        self._pending = np.zeros(len(self._stops), dtype=int)
        self.turned_ids: frozenset[int] = frozenset()  # the vehicles that turned off in the last step

    # -- population -------------------------------------------------------------------------
    @property
    def n_vehicles(self) -> int:
        return self._state.shape[0]

    def draw_desired_speed_mps(self, size: int | None = None):
        """Desired speeds ~ N(desired_speed_mps, desired_speed_std_mps), floored."""
        c = self.config
        return np.maximum(
            self._rng.normal(c.desired_speed_mps, c.desired_speed_std_mps, size),
            MIN_DESIRED_SPEED_MPS,
        )

    def add_vehicle(self, x_m: float, v_mps: float, desired_v_mps: float | None = None) -> int:
        """Insert one vehicle (front bumper at ``x_m``); returns its id."""
        v0 = float(self.draw_desired_speed_mps()) if desired_v_mps is None else float(desired_v_mps)
        row = np.zeros(N_COLS)
        row[[X, V, V0, LEN, COMMIT, BRAKE_UNTIL]] = (
            x_m,
            v_mps,
            v0,
            self.config.vehicle_length_m,
            NO_SIGNAL,
            -np.inf,
        )
        row[GO_T] = np.nan
        row[VID] = self._next_id
        self._next_id += 1
        k = int(np.searchsorted(self._state[:, X], x_m))
        self._state = np.insert(self._state, k, row, axis=0)
        return int(row[VID])

    def remove_overlapping(self, vid: int) -> None:
        """Remove vehicles overlapping the one with id ``vid`` (after a forced insertion)."""
        st = self._state
        k = int(np.flatnonzero(st[:, VID] == vid)[0])
        x, length = st[k, X], st[k, LEN]
        rear = st[:, X] - st[:, LEN]
        overlap = (st[:, X] > x - length - self.config.min_gap_m) & (
            rear < x + self.config.min_gap_m
        )
        overlap[k] = False
        self._state = st[~overlap]

    def remove_ids(self, ids) -> None:
        self._state = self._state[~np.isin(self._state[:, VID], np.asarray(ids))]

    def populate(self, from_m: float, to_m: float, density_veh_per_km: float, phases) -> None:
        """Place vehicles over ``(from_m, to_m]`` at a mean density (shifted-exponential gaps).

        Initial speeds are the equilibrium speed of the gap, capped by the desired speed and by
        the speed from which the vehicle can stop at ``b`` before a red or yellow stop line.
        """
        if density_veh_per_km <= 0.0:
            return
        c = self.config
        spacing_mean = M_PER_KM / density_veh_per_km
        extra_mean = max(spacing_mean - c.vehicle_length_m - INITIAL_GAP_MIN_M, 0.0)
        xs = []
        x_rear_limit = from_m
        while True:
            gap = INITIAL_GAP_MIN_M + (self._rng.exponential(extra_mean) if extra_mean > 0 else 0.0)
            x = x_rear_limit + gap + c.vehicle_length_m
            if x > to_m:
                break
            xs.append(x)
            x_rear_limit = x
        if not xs:
            return
        x = np.asarray(xs)
        v0 = self.draw_desired_speed_mps(len(x))
        gaps = np.append(x[1:] - c.vehicle_length_m - x[:-1], np.inf)
        v = np.minimum(v0, np.maximum(gaps - c.min_gap_m, 0.0) / c.time_headway_s)
        if len(self._stops):
            k = np.searchsorted(self._stops, x)
            kk = np.minimum(k, len(self._stops) - 1)
            blocked = (k < len(self._stops)) & (np.asarray(phases, dtype=int)[kk] != Phase.GREEN)
            v_stop = np.sqrt(
                2.0 * c.comfort_decel_mps2 * np.maximum(self._stops[kk] - x - c.min_gap_m, 0.0)
            )
            v = np.where(blocked, np.minimum(v, v_stop), v)
        rows = np.zeros((len(x), N_COLS))
        rows[:, X], rows[:, V], rows[:, V0] = x, v, v0
        rows[:, LEN], rows[:, GO_T], rows[:, COMMIT] = c.vehicle_length_m, np.nan, NO_SIGNAL
        rows[:, BRAKE_UNTIL] = -np.inf
        rows[:, VID] = np.arange(self._next_id, self._next_id + len(x))
        self._next_id += len(x)
        self._state = np.concatenate([self._state, rows])
        self._state = self._state[np.argsort(self._state[:, X], kind="stable")]

    def force_brake(self, vid: int, decel_mps2: float, until_s: float) -> None:
        """Make vehicle ``vid`` brake at least at ``decel_mps2`` until ``until_s``."""
        k = np.flatnonzero(self._state[:, VID] == vid)
        self._state[k, BRAKE_UNTIL] = until_s
        self._state[k, BRAKE_DECEL] = decel_mps2

    # -- queries ----------------------------------------------------------------------------
    def lead_of(self, s_m: float) -> tuple[int, float, float, float] | None:
        """``(id, rear position, speed, accel)`` of the first vehicle whose front is past s_m."""
        st = self._state
        k = int(np.searchsorted(st[:, X], s_m, side="right"))
        if k >= st.shape[0]:
            return None
        return int(st[k, VID]), float(st[k, X] - st[k, LEN]), float(st[k, V]), float(st[k, A])

    def vehicle(self, vid: int) -> tuple[int, float, float, float] | None:
        """``(id, rear position, speed, accel)`` of the vehicle with id ``vid`` (``None``: gone)."""
        st = self._state
        k = np.flatnonzero(st[:, VID] == vid)
        if not k.size:
            return None
        k = int(k[0])
        return int(st[k, VID]), float(st[k, X] - st[k, LEN]), float(st[k, V]), float(st[k, A])

    def snapshot(self) -> TrafficSnapshot:
        st = self._state
        return TrafficSnapshot(
            st[:, X].copy(),
            st[:, V].copy(),
            st[:, A].copy(),
            st[:, LEN].copy(),
            st[:, V0].copy(),
            st[:, VID].astype(int),
        )

    # -- dynamics ---------------------------------------------------------------------------
    def step(
        self, t_s: float, dt_s: float, phases, ego_s_m: float | None = None, ego_v_mps: float = 0.0
    ) -> None:
        """Advance all vehicles from ``t_s`` to ``t_s + dt_s``.

        ``phases`` holds the :class:`Phase` (as int) of every stop line at ``t_s``. ``ego_s_m``
        (front bumper) and ``ego_v_mps`` gate side-street entries: nobody enters behind or
        right in front of the ego. ``None``: no ego.
        """
        self.turned_ids = frozenset()
        if self._state.shape[0]:
            self._move(t_s, dt_s, np.asarray(phases, dtype=int))
        self._side_entries(dt_s, ego_s_m, ego_v_mps)

    def _move(self, t_s: float, dt_s: float, phases: np.ndarray) -> None:
        c = self.config
        st = self._state
        k_old = _move_kernel(
            st, self._stops, phases, t_s, dt_s, c.min_gap_m, c.time_headway_s, c.accel_mps2,
            c.comfort_decel_mps2, c.accel_exponent, c.coolness, c.startup_delay_s,
        )  # fmt: skip
        keep = st[:, X] <= self._road_end_m + EXIT_MARGIN_M
        if len(self._stops):
            crossed = self._stops.searchsorted(st[:, X]) > k_old
            if crossed.any():
                st[crossed, COMMIT] = NO_SIGNAL
                if c.turn_prob > 0.0:  # each crossing vehicle turns off with turn_prob
                    turn = np.zeros(st.shape[0], dtype=bool)
                    turn[crossed] = self._rng.random(int(crossed.sum())) < c.turn_prob
                    keep &= ~turn
                    self.turned_ids = frozenset(int(x) for x in st[turn, VID])
        if not keep.all():
            st = st[keep]
        if st.shape[0] > 1 and np.any(st[1:, X] < st[:-1, X]):  # only after a collision
            st = st[np.argsort(st[:, X], kind="stable")]
        self._state = st

    def _side_entries(self, dt_s: float, ego_s_m: float | None, ego_v_mps: float) -> None:
        """Poisson side-street arrivals, inserted just past the stop line when the gap allows."""
        c = self.config
        if c.side_inflow_veh_per_h <= 0.0 or not len(self._stops):
            return
        arrivals = self._rng.poisson(
            c.side_inflow_veh_per_h / S_PER_H * dt_s, len(self._stops)
        )
        self._pending = np.minimum(self._pending + arrivals, MAX_PENDING_ENTRIES)
        if ego_s_m is not None:
            self._pending[self._stops <= ego_s_m] = 0  # behind the ego: irrelevant to it
        for j in np.flatnonzero(self._pending):
            x_in = self._stops[j] + c.vehicle_length_m  # rear bumper on the stop line
            v_in = c.entry_speed_mps
            if self._entry_gap_ok(x_in, v_in, ego_s_m, ego_v_mps):
                self.add_vehicle(x_in, v_in)
                self._pending[j] -= 1

    def _entry_gap_ok(
        self, x_in: float, v_in: float, ego_s_m: float | None, ego_v_mps: float
    ) -> bool:
        c = self.config
        root_ab = 2.0 * math.sqrt(c.accel_mps2 * c.comfort_decel_mps2)
        st = self._state
        k = int(np.searchsorted(st[:, X], x_in))
        if k < st.shape[0]:  # leader of the entrant
            v_l = st[k, V]
            need = c.min_gap_m + max(0.0, v_in * c.time_headway_s + v_in * (v_in - v_l) / root_ab)
            if (st[k, X] - st[k, LEN]) - x_in < need:
                return False
        followers = [(st[k - 1, X], st[k - 1, V])] if k > 0 else []
        if ego_s_m is not None and ego_s_m < x_in:
            followers.append((ego_s_m, ego_v_mps))
        rear_in = x_in - c.vehicle_length_m
        for x_f, v_f in followers:
            need = c.min_gap_m + max(0.0, v_f * c.time_headway_s + v_f * (v_f - v_in) / root_ab)
            if rear_in - x_f < need:
                return False
        return True


# -- queue discharge ----------------------------------------------------------------------------
DISCHARGE_QUEUE_VEH = 24  # [veh] positions measured (more than a 150 m radar sees standing)
DISCHARGE_STOP_LINE_M = 1000.0  # [m] where the measured queue stands (room for it upstream)
DISCHARGE_APPROACH_S = 240.0  # [s] longest wait, after the last arrival, for the queue to stand still
DISCHARGE_MAX_S = 300.0  # [s] longest discharge waited for


def discharge_of(config: TrafficConfig, dt_s: float):
    """How a standing queue of this model clears (``ecoacc.models.queue.QueueDischarge``),
    measured by driving it: ``DISCHARGE_QUEUE_VEH`` vehicles at their mean desired speed, without
    entries or turns, queue up at a red stop line, then it turns green and each one's crossing
    delay after the onset is recorded (at the step's resolution, the environment's ``dt_s``).
    Deterministic; remembered per model and step."""
    keep = ("time_headway_s", "min_gap_m", "accel_mps2", "comfort_decel_mps2", "coolness",
            "vehicle_length_m", "startup_delay_s", "accel_exponent", "desired_speed_mps")
    return _discharge(tuple((k, float(getattr(config, k))) for k in keep), float(dt_s))


@functools.lru_cache(maxsize=16)
def _discharge(params: tuple[tuple[str, float], ...], dt_s: float):
    import dataclasses

    from ecoacc.models.queue import QueueDischarge

    p = dict(params)
    cfg = dataclasses.replace(TrafficConfig(), **p, side_inflow_veh_per_h=0.0, turn_prob=0.0,
                              desired_speed_std_mps=0.0)
    stop = DISCHARGE_STOP_LINE_M
    traffic = CorridorTraffic(cfg, [stop], 2.0 * stop, np.random.default_rng(0))
    spacing = cfg.vehicle_length_m + cfg.min_gap_m + cfg.desired_speed_mps * cfg.time_headway_s
    for k in range(DISCHARGE_QUEUE_VEH):  # in free flow, far enough apart to arrive one by one
        traffic.add_vehicle(stop - 200.0 - k * spacing, cfg.desired_speed_mps, cfg.desired_speed_mps)
    t, red, green = 0.0, [int(Phase.RED)], [int(Phase.GREEN)]
    st = traffic.snapshot()
    while np.any(st.v_mps > V_STOPPED_MPS):  # until the whole queue stands
        if t > DISCHARGE_APPROACH_S + DISCHARGE_QUEUE_VEH * spacing / cfg.desired_speed_mps:
            raise RuntimeError("the measured queue did not come to a standstill")  # a model that never stops
        traffic.step(t, dt_s, red)
        t += dt_s
        st = traffic.snapshot()
    order = np.argsort(-st.x_m)
    rears = stop - (st.x_m[order] - st.length_m[order])
    ids = st.vehicle_id[order]
    crossed: dict[int, float] = {}
    t0 = t
    while len(crossed) < len(ids) and t - t0 < DISCHARGE_MAX_S:
        traffic.step(t, dt_s, green)
        t += dt_s
        now = traffic.snapshot()
        for vid, x in zip(now.vehicle_id, now.x_m, strict=True):
            if x >= stop and int(vid) not in crossed:
                crossed[int(vid)] = t - t0
    clear = tuple(round(crossed[int(v)], 9) for v in ids if int(v) in crossed)
    return QueueDischarge(clear_s=clear, first_rear_m=float(rears[0]),
                          jam_spacing_m=float(np.mean(np.diff(rears))), headway_s=clear[-1] - clear[-2])


# -- compiled step (numba); the same equations as the vectorised reference functions above ----
@njit(cache=True)
def _acc_scalar(v, v0, gap, v_l, a_l, s0, t_head, a, b, delta, c):  # pragma: no cover - compiled
    """ACC-model acceleration of one vehicle (eq. 2.2-2.7), scalar twin of :func:`acc_accel`."""
    s = max(gap, MIN_MODEL_GAP_M)
    s_star = s0 + max(0.0, v * (t_head + (v - v_l) / (2.0 * math.sqrt(a * b))))
    z = s_star / s
    if v <= v0:
        a_free = a * (1.0 - (v / v0) ** delta)
        if z >= 1.0:
            a_iidm = a * (1.0 - z * z)
        elif a_free > MIN_FREE_ACCEL_MPS2:
            a_iidm = a_free * (1.0 - z ** (2.0 * a / a_free))
        else:
            a_iidm = 0.0
    else:
        a_free = -b * (1.0 - (v0 / v) ** (a * delta / b))
        a_iidm = a_free + a * (1.0 - z * z) if z >= 1.0 else a_free
    a_eff = min(a_l, a)
    if v_l * (v - v_l) < -2.0 * s * a_eff:
        a_cah = v * v * a_eff / (v_l * v_l - 2.0 * s * a_eff)
    else:
        dv_pos = max(v - v_l, 0.0)
        a_cah = a_eff - dv_pos * dv_pos / (2.0 * s)
    if a_iidm >= a_cah:
        return a_iidm
    return (1.0 - c) * a_iidm + c * (a_cah + b * math.tanh((a_iidm - a_cah) / b))


@njit(cache=True)
def _move_kernel(
    st, stops, phases, t_s, dt_s, s0, t_head, a, b, delta, c, delay
):  # pragma: no cover
    """Accelerations (leader or stop line, start-up delay, forced braking) and ballistic update.

    Updates ``st`` in place; returns each vehicle's next-stop-line index before the move.
    """
    n = st.shape[0]
    m = stops.shape[0]
    acc = np.empty(n)
    k_old = np.searchsorted(stops, st[:, X])
    for i in range(n):
        x, v, v0 = st[i, X], st[i, V], st[i, V0]
        free = i + 1 == n
        if free:
            gap, v_l, a_l = FREE_ROAD_GAP_M, v, 0.0
        else:
            gap, v_l, a_l = st[i + 1, X] - st[i + 1, LEN] - x, st[i + 1, V], st[i + 1, A]
        blocked = (not free) and v_l < V_STOPPED_MPS and gap < s0 + JAM_SLACK_M
        k = k_old[i]
        if k < m:  # a red, or a yellow it can stop for at b, is a standing obstacle
            d = stops[k] - x
            ph = phases[k]
            committed = st[i, COMMIT] == k
            can_stop = v * v <= 2.0 * b * max(d, MIN_MODEL_GAP_M)
            if ph == PHASE_YELLOW and not can_stop and not committed:
                st[i, COMMIT] = k
                committed = True
            if not committed and (ph == PHASE_RED or (ph == PHASE_YELLOW and can_stop)):
                if d < gap:  # the nearer of the leader and the stop line binds
                    gap, v_l, a_l, free = d, 0.0, 0.0, False
                blocked = blocked or d < s0 + JAM_SLACK_M
        if free:
            acc_i = (
                a * (1.0 - (v / v0) ** delta)
                if v <= v0
                else -b * (1.0 - (v0 / v) ** (a * delta / b))
            )
        else:
            acc_i = _acc_scalar(v, v0, gap, v_l, a_l, s0, t_head, a, b, delta, c)
        if v < V_STOPPED_MPS:  # start-up delay: moves off `delay` after it is released
            if blocked:
                st[i, GO_T] = np.nan
            elif np.isnan(st[i, GO_T]):
                st[i, GO_T] = t_s + delay
            if not st[i, GO_T] <= t_s + TIME_EPS_S:
                acc_i = min(acc_i, 0.0)
        else:
            st[i, GO_T] = np.nan
        if st[i, BRAKE_UNTIL] > t_s:
            acc_i = min(acc_i, -st[i, BRAKE_DECEL])
        acc[i] = acc_i
    for i in range(n):  # simultaneous ballistic update; stop where the speed reaches 0
        v = st[i, V]
        v_new = v + acc[i] * dt_s
        if v_new < 0.0:
            dx = v * v / (2.0 * max(-acc[i], MIN_FREE_ACCEL_MPS2))
            v_new = 0.0
        else:
            dx = v * dt_s + 0.5 * acc[i] * dt_s * dt_s
        st[i, A] = (v_new - v) / dt_s
        st[i, V] = v_new
        st[i, X] += dx
    return k_old


register_kernels(__name__)
