"""Ego sensors of the built-in environment: a forward radar and the V2I SPaT receiver.

Radar: the closest vehicle ahead in the lane, bumper-to-bumper gap and relative speed (lead
minus ego), with optional zero-mean Gaussian noise of stated standard deviation, and nothing
(``None``) beyond ``range_m``. SPaT: every signal whose stop line lies ahead of the ego's
front bumper (nearest first), optionally only those within ``range_m``; phase and time to
change are the true ones (V2I is exact), with the J2735 timing details of an exact broadcast
(min = max = likely end, confidence 1) or of an actuated one (earliest and latest end).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ecoacc.models.observation import RadarTrack, SpatMessage
from ecoacc.models.signals import Phase

DEFAULT_RADAR_RANGE_M = 150.0  # [m] typical long-range automotive radar


@dataclass(frozen=True)
class Radar:
    """Forward radar: ``measure(true_gap, true_rel_speed) -> RadarTrack | None``."""

    range_m: float = DEFAULT_RADAR_RANGE_M
    gap_noise_std_m: float = 0.0
    speed_noise_std_mps: float = 0.0

    def measure(
        self, gap_m: float | None, rel_speed_mps: float, rng: np.random.Generator
    ) -> RadarTrack | None:
        """The track of the vehicle ahead, or None if there is none within range (true gap)."""
        if gap_m is None or gap_m > self.range_m:
            return None
        if self.gap_noise_std_m > 0.0:
            gap_m = gap_m + float(rng.normal(0.0, self.gap_noise_std_m))
        if self.speed_noise_std_mps > 0.0:
            rel_speed_mps = rel_speed_mps + float(rng.normal(0.0, self.speed_noise_std_mps))
        return RadarTrack(gap_m=gap_m, rel_speed_mps=rel_speed_mps)


@dataclass(frozen=True)
class SpatReceiver:
    """V2I receiver: SPaT of every signal ahead, nearest first (``range_m=None``: all of them)."""

    range_m: float | None = None

    def receive(
        self,
        positions_m: Sequence[float],
        phases: Sequence[Phase],
        time_to_change_s: Sequence[float],
        s_m: float,
        t_s: float,
        max_time_to_change_s: Sequence[float] | None = None,
        likely_time_to_change_s: Sequence[float] | None = None,
        queue_length_m: Sequence[float] | None = None,
    ) -> tuple[SpatMessage, ...]:
        """Messages for the stop lines strictly ahead of the front bumper ``s_m`` at time ``t_s``.

        ``positions_m`` (increasing), ``phases`` and ``time_to_change_s`` describe every signal
        at ``t_s``. Without ``max_time_to_change_s`` the timing is exact (J2735: min = max =
        likely end, confidence 1); with it (an actuated controller) ``time_to_change_s`` is the
        earliest change, ``max_time_to_change_s`` the latest (NaN: unknown, not broadcast) and
        ``likely_time_to_change_s`` the controller's estimate (NaN or absent: not broadcast; no
        confidence is broadcast with it). ``queue_length_m``: each approach's standing queue
        (J2735 ``queueLength``, whole metres), broadcast when given.
        """
        out = []
        for i, pos in enumerate(positions_m):
            if pos <= s_m:
                continue
            if self.range_m is not None and pos - s_m > self.range_m:
                break  # signals are in increasing position
            ttc = float(time_to_change_s[i])
            if max_time_to_change_s is None:
                hi, likely, conf = ttc, ttc, 1.0
            else:
                hi = float(max_time_to_change_s[i])
                hi = hi if math.isfinite(hi) else None
                likely = None if likely_time_to_change_s is None else float(likely_time_to_change_s[i])
                likely = likely if likely is not None and math.isfinite(likely) else None
                exact = hi is not None and hi == ttc
                conf = 1.0 if exact else None
                likely = ttc if exact else likely
            out.append(
                SpatMessage(
                    signal_index=i,
                    position_m=float(pos),
                    phase=phases[i],
                    time_to_change_s=ttc,
                    timestamp_s=t_s,
                    min_time_to_change_s=ttc,
                    max_time_to_change_s=hi,
                    likely_time_to_change_s=likely,
                    likely_confidence=conf,
                    queue_length_m=None if queue_length_m is None else float(queue_length_m[i]),
                )
            )
        return tuple(out)
