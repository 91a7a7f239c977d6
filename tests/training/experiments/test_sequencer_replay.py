"""A real flight that turns away from its track, replayed from its tlog: the sequencer
passes each waypoint once per real passage (the old eq. 10 rule cascaded)."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from bridge_fixture import REPO, running_bridge

from common.trackfile import load_track
from flightmath.features import waypoint_vector_body
from flightmath.frames import rotation_global_to_body
from training.experiments.scoring import flight_trajectory

pytestmark = pytest.mark.slow
TASK1, TASK2 = "configs/tracks/task1.yaml", "configs/tracks/task2.yaml"


def naive_eq10_count(track, cols) -> int:
    """The old rule, as a reference loop: i advances whenever it is behind the body x-axis."""
    k = 0
    for p, (roll, pitch, yaw) in zip(cols["position_enu_m"], cols["attitude_rad"], strict=True):
        t = rotation_global_to_body(roll, pitch, yaw)
        if waypoint_vector_body(track.waypoint(k), p, t)[0] <= 0:
            k += 1
    return k


def test_flight_that_turns_away_is_not_counted_as_passing_the_track(tmp_path):
    """The vehicle's mission is task 1 (first turn right); the expert flies task 2 (first
    turn left), i.e. it turns away from task 1 after their shared first waypoint."""
    tlog = tmp_path / "away.tlog"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_proc, port):
        r = subprocess.run(
            [sys.executable, "-m", "companion", "--connect", f"udp:127.0.0.1:{port}",
             "--pilot", "expert", "--track", TASK2, "--waypoints", "3", "--seed", "3",
             "--record", str(tlog), "--quiet"],
            cwd=REPO, env=env, capture_output=True, text=True, timeout=180,
        )  # fmt: skip
    assert r.returncode == 0, r.stderr
    task1, origin = load_track(REPO / TASK1)
    np.testing.assert_allclose(task1.waypoints_enu[0], load_track(REPO / TASK2)[0].waypoints_enu[0])
    cols = flight_trajectory(tlog, task1, origin)
    assert len(cols["t_s"]) > 1000
    # Under the old rule the left-hand pentagon "passes" task 1's waypoints one after another.
    assert naive_eq10_count(task1, cols) >= 5
    # Corrected: only the shared first waypoint was passed, close by.
    k = cols["waypoint_k"]
    assert k[-1] == 1 and np.all(np.diff(k) >= 0)
    first = np.flatnonzero(k == 1)[0]
    d0 = np.linalg.norm(cols["position_enu_m"][:first] - task1.waypoints_enu[0], axis=1).min()
    assert d0 < 150.0
    assert math.isfinite(d0)
