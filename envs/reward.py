"""The environment's reward and its end-of-episode rule, for RL users (docs/gym.md).

Per control frame t (after the pilot's stick was held for 0.1 s)::

    r_t = progress_per_km * (|w - p_{t-1}| - |w - p_t|) / 1000          (progress, km)
        + pass_bonus * max(0, 1 - d_pass / REACHED_M)    on a waypoint pass
        - crash_penalty                                  on a crash or departure

w is the waypoint that was current during the frame (the one the sequencer tested),
p the pipeline's position estimate, d_pass the pass's minimum distance, the same
number the evaluation's d-bar (eq. 12) averages; a pass more than REACHED_M = 1 km
away (the evaluation's miss) earns no bonus. The sum of the progress terms telescopes:
over a flight it is how much nearer the waypoints the aircraft got, in km.

The episode ends (terminated) on a crash (the vehicle reports one) or when the aircraft
leaves the evaluation's altitude band: more than DEPARTURE_ALT_BAND_M = 600 m from the
mean altitude of the track's waypoints (``training.experiments.evaluate``).

``WaypointReward`` keeps the per-episode state and is fed one frame at a time, by the
environment live and by the Minari exporter from a dataset's rows, so both compute
the same rewards from the same frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.tasks import DEPARTURE_ALT_BAND_M, REACHED_M
from flightmath.tracks import Track


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward terms (module docstring)."""

    progress_per_km: float = 1.0
    """Reward per km flown towards the current waypoint (negative when flying away)."""
    pass_bonus: float = 5.0
    """Bonus of a pass at 0 m; it falls linearly to 0 at REACHED_M (1 km)."""
    crash_penalty: float = 20.0
    """Subtracted once, on the frame a crash or a departure from the altitude band ends
    the episode."""

    def __post_init__(self) -> None:
        for name in ("progress_per_km", "pass_bonus", "crash_penalty"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"reward.{name} must be a finite number >= 0, got {v!r}")


@dataclass(frozen=True)
class RewardTerms:
    """One frame's reward and its parts."""

    reward: float
    """The total r_t."""
    progress_km: float
    """Distance gained towards the waypoint current during the frame, km."""
    pass_distance_m: float | None
    """Minimum distance of the waypoint passed on this frame, m (None: no pass)."""


def departure(altitude_m: float, track: Track) -> str | None:
    """Why the aircraft counts as departed from controlled flight, or None: the evaluation's
    altitude band around the waypoints' mean altitude."""
    off = abs(float(altitude_m) - float(track.waypoints_enu[:, 2].mean()))
    if not off <= DEPARTURE_ALT_BAND_M:  # NaN too
        return (
            f"left the altitude band (more than {DEPARTURE_ALT_BAND_M:.0f} m from the "
            "waypoints' altitude)"
        )
    return None


class WaypointReward:
    """r_t frame by frame: ``start`` on an episode's first frame, then ``step`` on each."""

    def __init__(self, track: Track, config: RewardConfig | None = None) -> None:
        self.track = track
        self.config = config or RewardConfig()
        self._p: np.ndarray | None = None
        self._k = 0
        self._min_m = math.inf

    def start(self, position_enu: np.ndarray, waypoint_k: int) -> None:
        """The episode's first frame (no reward: nothing was flown yet)."""
        self._p, self._k, self._min_m = None, 0, math.inf
        self._observe(np.asarray(position_enu, float), int(waypoint_k))

    def step(self, position_enu: np.ndarray, waypoint_k: int, *, ended: bool) -> RewardTerms:
        """The next frame: its position estimate, the waypoints passed after it
        (``Frame.waypoint_k``), and whether a crash or departure ends the episode on it."""
        if self._p is None:
            raise RuntimeError("WaypointReward.step before start")
        c = self.config
        p = np.asarray(position_enu, float)
        if not np.all(np.isfinite(p)):  # a numerical crash: no position to score
            p = self._p
        w = self.track.waypoint(self._k)
        progress_km = (float(np.linalg.norm(w - self._p)) - float(np.linalg.norm(w - p))) / 1000.0
        passed = self._observe(p, int(waypoint_k))
        r = c.progress_per_km * progress_km
        if passed is not None:
            r += c.pass_bonus * max(0.0, 1.0 - passed / REACHED_M)
        if ended:
            r -= c.crash_penalty
        return RewardTerms(reward=float(r), progress_km=progress_km, pass_distance_m=passed)

    def _observe(self, p: np.ndarray, k: int) -> float | None:
        """As the sequencer: the minimum distance to the waypoint current during this frame,
        reported and reset when the frame passed it."""
        self._min_m = min(self._min_m, float(np.linalg.norm(self.track.waypoint(self._k) - p)))
        passed = None
        if k > self._k:
            passed, self._min_m = self._min_m, math.inf
        self._p, self._k = p, k
        return passed
