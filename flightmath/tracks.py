"""The paper's task tracks, generated from their parameters (SPEC.md section 3).

A track lives in the local frame (x east, y north, z up, metres). It starts at
``start_enu`` heading for ``waypoints_enu[0]``. ``leg_m`` is the nominal leg
length d used to normalise the waypoint distance in the state (eq. 11); it is
the length of the first leg (start -> first waypoint) on every task. A track
rebuilt from a downloaded mission cannot know the start point (home is where the
vehicle armed), so there d is given or taken from the waypoints
(``flightmath.mission``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .frames import heading_of


class TrackError(ValueError):
    """A track definition is impossible (with the offending value)."""


@dataclass(frozen=True)
class Track:
    """A sequence of waypoints in the local frame.

    waypoints_enu: (N, 3) metres, N >= 1, in flying order.
    closed: after the last waypoint comes the first again (laps).
    """

    name: str
    waypoints_enu: np.ndarray
    closed: bool
    leg_m: float
    start_enu: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        wps = np.asarray(self.waypoints_enu, dtype=float)
        if wps.ndim != 2 or wps.shape[1] != 3 or len(wps) < 1:
            raise TrackError(f"track {self.name!r}: waypoints must be (N, 3), got {wps.shape}")
        if not np.all(np.isfinite(wps)):
            raise TrackError(f"track {self.name!r}: non-finite waypoint coordinates")
        if not (self.leg_m > 0 and math.isfinite(self.leg_m)):
            raise TrackError(f"track {self.name!r}: leg_m must be > 0, got {self.leg_m}")
        object.__setattr__(self, "waypoints_enu", wps)
        object.__setattr__(self, "start_enu", np.asarray(self.start_enu, dtype=float).reshape(3))
        # the same coordinates as Python floats, for the per-frame code (issue 18)
        object.__setattr__(self, "_wp_floats", tuple(tuple(w) for w in wps.tolist()))
        object.__setattr__(self, "_start_floats", tuple(self.start_enu.tolist()))

    @property
    def n_waypoints(self) -> int:
        return len(self.waypoints_enu)

    @property
    def start_heading_rad(self) -> float:
        """Heading from the start point to the first waypoint (from north, towards east)."""
        return heading_of(self.waypoints_enu[0, :2] - self.start_enu[:2])

    def waypoint(self, k: int) -> np.ndarray:
        """The k-th waypoint passed (k = 0, 1, 2, ...): wraps on a closed track,
        and stays on the last one after the end of an open track."""
        n = self.n_waypoints
        return self.waypoints_enu[k % n] if self.closed else self.waypoints_enu[min(k, n - 1)]

    def waypoint_floats(self, k: int) -> tuple[float, float, float]:
        """``waypoint(k)`` as three floats (the same values)."""
        n = self.n_waypoints
        return self._wp_floats[k % n] if self.closed else self._wp_floats[min(k, n - 1)]

    @property
    def start_floats(self) -> tuple[float, float, float]:
        """``start_enu`` as three floats."""
        return self._start_floats

    def leg_lengths_m(self) -> np.ndarray:
        """Lengths of the legs start->w1, w1->w2, ... (and wN->w1 if closed), horizontal."""
        pts = np.vstack([self.start_enu, self.waypoints_enu])
        if self.closed:
            pts = np.vstack([pts, self.waypoints_enu[:1]])
        return np.linalg.norm(np.diff(pts[:, :2], axis=0), axis=1)

    def turn_angles_deg(self) -> np.ndarray:
        """Signed heading change at each waypoint (positive = turn right)."""
        pts = np.vstack([self.start_enu, self.waypoints_enu])
        if self.closed:
            pts = np.vstack([pts, self.waypoints_enu[:1]])
        headings = [heading_of(b[:2] - a[:2]) for a, b in zip(pts[:-1], pts[1:], strict=True)]
        turns = np.diff(headings)
        return np.degrees((turns + math.pi) % (2 * math.pi) - math.pi)

    def mirrored(self, name: str | None = None) -> Track:
        """The track mirrored about the global y-axis (x -> -x): task 2 from task 1."""
        flip = np.array([-1.0, 1.0, 1.0])
        return Track(
            name=name or f"{self.name}-mirrored",
            waypoints_enu=self.waypoints_enu * flip,
            closed=self.closed,
            leg_m=self.leg_m,
            start_enu=self.start_enu * flip,
        )


def polygon_track(
    name: str,
    *,
    n_sides: int,
    leg_m: float,
    turn_deg: float,
    alt_m: float,
    start_heading_deg: float = 0.0,
    clockwise: bool = True,
) -> Track:
    """A closed regular polygon flown from the origin (task 1: 5 sides, 15 km, 72 deg).

    The start point is the last waypoint of the lap: the aircraft starts on the
    track at a vertex, heading for the first waypoint.
    """
    if n_sides < 3:
        raise TrackError(f"track {name!r}: n_sides must be >= 3, got {n_sides}")
    if abs(abs(turn_deg) * n_sides - 360.0) > 1e-6:
        raise TrackError(
            f"track {name!r}: {n_sides} turns of {turn_deg} deg do not close a polygon"
        )
    sign = 1.0 if clockwise else -1.0
    heading = math.radians(start_heading_deg)
    p = np.array([0.0, 0.0, alt_m])
    start = p.copy()
    wps = []
    for _ in range(n_sides):
        p = p + leg_m * np.array([math.sin(heading), math.cos(heading), 0.0])
        wps.append(p.copy())
        heading += sign * math.radians(abs(turn_deg))
    wps[-1] = start.copy()  # remove round-off: the lap closes exactly
    return Track(name=name, waypoints_enu=np.array(wps), closed=True, leg_m=leg_m, start_enu=start)


def zigzag_track(
    name: str,
    *,
    n_waypoints: int,
    leg_m: float,
    alpha_step_deg: float,
    growth: float,
    alt_m: float,
) -> Track:
    """Task 3: x_j = x_{j-1} + lambda_j sin(alpha_j), y_j = y_{j-1} + lambda_j cos(alpha_j).

    alpha_j = (-1)^(j-1) * j * alpha_step (3, -6, 9, ... deg), lambda_j = d * growth^(j-1).
    """
    if n_waypoints < 1:
        raise TrackError(f"track {name!r}: n_waypoints must be >= 1, got {n_waypoints}")
    p = np.array([0.0, 0.0, alt_m])
    start = p.copy()
    wps = []
    for j in range(1, n_waypoints + 1):
        alpha = math.radians((-1) ** (j - 1) * j * alpha_step_deg)
        lam = leg_m * growth ** (j - 1)
        p = p + lam * np.array([math.sin(alpha), math.cos(alpha), 0.0])
        wps.append(p.copy())
    return Track(name=name, waypoints_enu=np.array(wps), closed=False, leg_m=leg_m, start_enu=start)


def random_turns_track(
    name: str,
    *,
    seed: int,
    n_waypoints: int,
    leg_m: float,
    leg_m_max: float,
    turn_deg_min: float,
    turn_deg_max: float,
    alt_m: float,
    start_heading_deg: float = 0.0,
    reverse_share: float | None = None,
) -> Track:
    """An open track of random turns, one draw per ``seed`` (a training track: DAgger
    flights, never an evaluation task). The first leg is ``leg_m`` long (the nominal d, as
    on every task) on ``start_heading_deg``; every later leg turns by an angle drawn
    uniformly from [turn_deg_min, turn_deg_max], to the left or the right with equal odds
    (so some turns reverse the last one, as task 3's do, and some carry on, as tasks 1 and
    2's do), and is drawn uniformly from [leg_m, leg_m_max] long.

    ``reverse_share``: instead of even odds for the side, each turn after the first reverses
    the last one's side with this probability (1: a zig-zag of random turns, every turn
    reversing, as all of task 3's do; 0: every turn to the first one's side). The first
    turn's side stays at even odds; None draws exactly as without it."""
    if n_waypoints < 1:
        raise TrackError(f"track {name!r}: n_waypoints must be >= 1, got {n_waypoints}")
    if not (0 < leg_m <= leg_m_max and math.isfinite(leg_m_max)):
        raise TrackError(f"track {name!r}: need 0 < leg_m <= leg_m_max, got {leg_m}, {leg_m_max}")
    if not 0 <= turn_deg_min <= turn_deg_max <= 180:
        raise TrackError(f"track {name!r}: need 0 <= turn_deg_min <= turn_deg_max <= 180, "
                         f"got {turn_deg_min}, {turn_deg_max}")  # fmt: skip
    if reverse_share is not None and not 0.0 <= reverse_share <= 1.0:
        raise TrackError(f"track {name!r}: reverse_share must be in [0, 1], got {reverse_share}")
    rng = np.random.default_rng(seed)
    p = np.array([0.0, 0.0, alt_m])
    start = p.copy()
    heading = math.radians(start_heading_deg)
    wps = []
    side = 0.0  # the last turn's side (+1 / -1), none yet
    for j in range(n_waypoints):
        lam = leg_m
        if j:
            size = rng.uniform(turn_deg_min, turn_deg_max)
            if reverse_share is None or side == 0.0:
                side = 1.0 if rng.random() < 0.5 else -1.0
            else:
                side = -side if rng.random() < reverse_share else side
            heading += math.radians(size * side)
            lam = rng.uniform(leg_m, leg_m_max)
        p = p + lam * np.array([math.sin(heading), math.cos(heading), 0.0])
        wps.append(p.copy())
    return Track(name=name, waypoints_enu=np.array(wps), closed=False, leg_m=leg_m, start_enu=start)
