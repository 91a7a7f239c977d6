"""The current waypoint i on a track, and when it is passed (SPEC.md section 2).

One rule for flight (the companion's state), logs (the dataset builder) and
metrics (eq. 12), because all three go through ``StatePipeline``:

    waypoint i is passed on the first frame at which either
      reached:  Delta'_x <= 0 (i is behind the body x-axis, the paper's eq. 10 test)
                and the aircraft has come within ``reach_radius_m`` of i while i
                was current, and its bank is within ``reach_max_bank_deg``, or
      crossed:  the aircraft crosses the finish line through i perpendicular to
                the inbound leg (previous waypoint -> i, horizontal), going
                forward (ArduPilot's ``past_interval_finish_line``), having
                approached i: come at least ``approach_m`` nearer to it than
                it was when i became current.

The edge cases (issue 21, measured on ArduPlane SITL): "behind the body x-axis"
is a statement about where the nose points, so a steep roll-and-pull can swing
a waypoint 967 m away behind the nose; past the envelope's bank the aircraft is
not flying the track, and such a frame does not pass i (the next frame back
inside the bank limit can). A run that starts next to i's finish line, far to
the side, would cross it on the first frames without ever flying towards i
(2.8 km in SITL); a crossing counts only after a real approach. Where a frame
carries no bank (synthetic logs, the reward helpers), the bank test is skipped.

Why not eq. 10 alone: "i is behind the body x-axis" is true of every remaining
waypoint once an aircraft turns away from the track, so i would advance through
all of them in consecutive frames (a cascade) -- corrupting the policy's own
state and the evaluation. Here each advance needs a real passage: coming near
i, or a forward crossing of its finish line, and a crossing is a change of
side, so one frame can pass at most one waypoint and the next waypoint's line
must be crossed anew. A waypoint passed by the finish line far away keeps its
(large) minimum distance; evaluation counts a pass more than 1 km away as a miss.

While j is current the minimum of ||Delta_{j,t}|| is kept; eq. 12 averages these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .features import body_vector
from .tracks import Track

#: Default radius within which "i fell behind the body x-axis" counts as a pass, m.
#: It equals the evaluation's miss threshold: nearer than this, the paper's eq. 10
#: switch applies unchanged (the expert and the paper's policies pass 40-220 m away).
REACH_RADIUS_M = 1000.0
#: Largest |bank| at which a waypoint can be "reached", deg: the companion's envelope limit.
REACH_MAX_BANK_DEG = 85.0
#: How much nearer than at its start a waypoint must have come for a crossing to count, m.
APPROACH_M = 500.0


@dataclass(frozen=True)
class WaypointPass:
    """Waypoint number ``k`` (0-based count along the track) was passed."""

    k: int
    waypoint_index: int
    min_distance_m: float
    t_s: float
    how: str = "reached"
    """``reached`` (came within the radius and i fell behind) or ``crossed`` (finish line)."""


def finish_line_fraction(position_enu: np.ndarray, a_enu: np.ndarray, b_enu: np.ndarray) -> float:
    """How far along the horizontal leg a -> b the position's projection lies (0 at a,
    1 on the line through b perpendicular to the leg). NaN for a zero-length leg."""
    p, a, b = (np.asarray(v, float).tolist() for v in (position_enu, a_enu, b_enu))
    return _fraction(p, a, b)


def _fraction(p, a, b) -> float:
    """``finish_line_fraction`` on floats (the one implementation)."""
    abx, aby = b[0] - a[0], b[1] - a[1]
    n2 = abx * abx + aby * aby
    if n2 < 1e-9:
        return math.nan
    return ((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / n2


class WaypointSequencer:
    """Current waypoint i on a track; see the module docstring for the passage rule."""

    def __init__(
        self,
        track: Track,
        *,
        reach_radius_m: float = REACH_RADIUS_M,
        reach_max_bank_deg: float = REACH_MAX_BANK_DEG,
        approach_m: float = APPROACH_M,
    ) -> None:
        if not (reach_radius_m > 0 and math.isfinite(reach_radius_m)):
            raise ValueError(f"reach_radius_m must be > 0, got {reach_radius_m}")
        if not 0 < reach_max_bank_deg <= 180:
            raise ValueError(f"reach_max_bank_deg must be in (0, 180], got {reach_max_bank_deg}")
        if not (approach_m >= 0 and math.isfinite(approach_m)):
            raise ValueError(f"approach_m must be >= 0, got {approach_m}")
        self.track = track
        self.reach_radius_m = float(reach_radius_m)
        self.reach_max_bank_rad = math.radians(reach_max_bank_deg)
        self.approach_m = float(approach_m)
        self.k = 0  # number of waypoints passed so far
        self._min_m = math.inf
        self._start_m: float | None = None  # distance to i on its first frame as current
        self._fraction: float | None = None  # along the inbound leg, last frame

    @property
    def laps(self) -> int:
        return self.k // self.track.n_waypoints

    @property
    def finished(self) -> bool:
        """An open track is finished when its last waypoint has been passed."""
        return (not self.track.closed) and self.k >= self.track.n_waypoints

    def current(self) -> np.ndarray:
        return self.track.waypoint(self.k)

    def following(self) -> np.ndarray:
        return self.track.waypoint(self.k + 1)

    def inbound_start(self) -> np.ndarray:
        """Where the leg into the current waypoint starts: the previous waypoint, or the
        track's start point for the first one."""
        return self.track.waypoint(self.k - 1) if self.k else self.track.start_enu

    def update(
        self,
        position_enu: np.ndarray,
        t_global_to_body: np.ndarray,
        t_s: float,
        *,
        bank_rad: float | None = None,
    ) -> WaypointPass | None:
        """Advance on a passage; return the pass event (at most one per call).
        ``bank_rad``: the roll angle of this frame, for the reach rule's bank limit."""
        return self.update_floats(
            np.asarray(position_enu, float).tolist(),
            np.asarray(t_global_to_body, float).tolist(),
            t_s,
            bank_rad=bank_rad,
        )

    def update_floats(
        self,
        position: tuple[float, float, float],
        rows: tuple[tuple[float, ...], ...],
        t_s: float,
        *,
        bank_rad: float | None = None,
    ) -> WaypointPass | None:
        """``update`` with the position as three floats and T as its rows
        (``frames.rotation_rows``): what the pipeline calls every frame."""
        if self.finished:
            return None
        track = self.track
        wp = track.waypoint_floats(self.k)
        dx, dy, dz = wp[0] - position[0], wp[1] - position[1], wp[2] - position[2]
        dist_m = math.sqrt(dx * dx + dy * dy + dz * dz)
        if self._start_m is None:
            self._start_m = dist_m
        if dist_m < self._min_m:
            self._min_m = dist_m
        start = track.waypoint_floats(self.k - 1) if self.k else track.start_floats
        frac = _fraction(position, start, wp)
        crossed = self._fraction is not None and self._fraction < 1.0 <= frac
        self._fraction = frac
        behind = body_vector(rows, wp, position)[0] <= 0.0
        level = bank_rad is None or abs(bank_rad) <= self.reach_max_bank_rad
        approached = self._start_m - self._min_m >= self.approach_m
        if behind and level and self._min_m <= self.reach_radius_m:
            how = "reached"
        elif crossed and approached:
            how = "crossed"
        else:
            return None
        event = WaypointPass(
            k=self.k,
            waypoint_index=self.k % self.track.n_waypoints,
            min_distance_m=self._min_m,
            t_s=t_s,
            how=how,
        )
        self.k += 1
        self._min_m = math.inf
        self._start_m = None
        self._fraction = None  # the next line must be crossed from this frame on
        return event
