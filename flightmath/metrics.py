"""Flight metrics of the paper (SPEC.md section 6).

d-bar (eq. 12): mean over the K waypoints passed of min_t ||Delta_{j,t}||, the
minimum taken while j is the current waypoint (``WaypointSequencer`` keeps it).
d-bar tau* (eq. 13): mean over the policy's positions of the distance to the
nearest position of the expert trajectory tau*.
"""

from __future__ import annotations

import numpy as np

#: The evaluation's altitude band: a flight more than this from the waypoints' mean
#: altitude has left the task (training.experiments.evaluate; the companion's envelope).
ALT_BAND_M = 600.0


def altitude_offset_m(alt_m, track) -> np.ndarray:
    """Altitude minus the track's mean waypoint altitude, m (the altitude band's test)."""
    return np.asarray(alt_m, dtype=float) - float(np.mean(track.waypoints_enu[:, 2]))


def mean_passing_distance(min_distances_m: np.ndarray) -> float:
    """d-bar (eq. 12), metres. NaN when no waypoint was passed."""
    d = np.asarray(min_distances_m, dtype=float)
    return float(d.mean()) if d.size else float("nan")


def bootstrap_std(
    values: np.ndarray, *, rng: np.random.Generator, n_resamples: int = 2000
) -> float:
    """1-sigma spread of the mean of ``values`` by bootstrap resampling."""
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return float("nan")
    idx = rng.integers(0, v.size, size=(n_resamples, v.size))
    return float(v[idx].mean(axis=1).std(ddof=1))


def trajectory_deviation(policy_xyz_m: np.ndarray, expert_xyz_m: np.ndarray) -> float:
    """d-bar tau* (eq. 13): mean nearest-neighbour distance to the expert's positions, m."""
    p = np.asarray(policy_xyz_m, dtype=float).reshape(-1, 3)
    e = np.asarray(expert_xyz_m, dtype=float).reshape(-1, 3)
    if len(p) == 0 or len(e) == 0:
        return float("nan")
    # imported here: scipy.spatial is about 0.3 s of every companion's start (the companion
    # imports this module for d-bar alone)
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(e).query(p, k=1)
    return float(np.mean(dist))


def leave_one_out_deviation(laps_xyz_m: list[np.ndarray]) -> np.ndarray:
    """The paper's baseline: d-bar tau* of each lap against all the other laps."""
    out = []
    for i, lap in enumerate(laps_xyz_m):
        others = [p for j, p in enumerate(laps_xyz_m) if j != i]
        out.append(trajectory_deviation(lap, np.vstack(others)) if others else float("nan"))
    return np.array(out)
