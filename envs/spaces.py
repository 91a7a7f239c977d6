"""The environment's observation and action spaces (the paper's state and sticks).

Observation: the 12-D state x_t of SPEC.md section 2 (eq. 7-11), built by
``flightmath.pipeline.StatePipeline`` exactly as the companion builds it in flight,
as float32 and clipped to the bounds below (the clip only ever removes float32
round-off at +-0.5 and +-1, and bounds values no controlled flight reaches):

==== ============ ====== ============== ==============================================
idx  name         unit   range          meaning
==== ============ ====== ============== ==============================================
0    pitch_n      1      [-0.5, 0.5]    pitch theta / pi
1    roll_n       1      [-0.5, 0.5]    roll phi / (2 pi)
2    roll_rate    rad/s  [-20, 20]      phi_dot (Euler-angle derivative, not p)
3    pitch_rate   rad/s  [-20, 20]      theta_dot (Euler-angle derivative, not q)
4    yaw_rate     rad/s  [-20, 20]      psi_dot (Euler-angle derivative, not r)
5-7  wp_i_{x,y,z} 1      [-1, 1]        unit vector to the current waypoint i, body frame
8-10 wp_n_{x,y,z} 1      [-1, 1]        unit vector to waypoint i+1, body frame
11   dist_i_n     1      [0, 100]       distance to waypoint i / the track's leg length d
==== ============ ====== ============== ==============================================

Body frame: x forward, y right wing, z down (eq. 3). The names and units are
``flightmath.features.FEATURE_NAMES`` / ``FEATURE_UNITS``; a feature change there
changes ``FEATURE_VERSION``, which Minari datasets record.

Action: ``Box(-1, 1, (3,), float32)``, the sticks [aileron, elevator, rudder]
(+ rolls right, + is stick back / nose up, + yaws right), held for one 0.1 s control
frame. They reach the vehicle as RC_CHANNELS_OVERRIDE PWM 1500 + 500 u (whole
microseconds, so steps of 0.002), exactly as the companion sends them.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from flightmath.features import FEATURE_NAMES, N_ACTIONS, N_FEATURES

#: Largest Euler-angle rate the observation carries, rad/s (the F-16 rolls at ~5 rad/s;
#: only the yaw rate near vertical flight, where tan(theta) diverges, gets near it).
MAX_RATE_RAD_S = 20.0
#: Largest waypoint distance the observation carries, in leg lengths (task 1: 1,500 km).
MAX_DISTANCE_LEGS = 100.0

OBS_LOW = np.array(
    [-0.5, -0.5] + [-MAX_RATE_RAD_S] * 3 + [-1.0] * 6 + [0.0], dtype=np.float32
)  # (12,)
OBS_HIGH = np.array(
    [0.5, 0.5] + [MAX_RATE_RAD_S] * 3 + [1.0] * 6 + [MAX_DISTANCE_LEGS], dtype=np.float32
)  # (12,)
assert len(OBS_LOW) == N_FEATURES == len(FEATURE_NAMES)


def observation_space() -> spaces.Box:
    """``Box(OBS_LOW, OBS_HIGH, (12,), float32)``: the state table above."""
    return spaces.Box(OBS_LOW, OBS_HIGH, shape=(N_FEATURES,), dtype=np.float32)


def action_space() -> spaces.Box:
    """``Box(-1, 1, (3,), float32)``: [aileron, elevator, rudder]."""
    return spaces.Box(-1.0, 1.0, shape=(N_ACTIONS,), dtype=np.float32)


def to_observation(x: np.ndarray) -> np.ndarray:
    """State(s) x (..., 12) from the pipeline -> observation(s), float32 within the bounds."""
    return np.clip(np.asarray(x, dtype=np.float32), OBS_LOW, OBS_HIGH)


def space_mismatch(observation: spaces.Space, action: spaces.Space) -> str | None:
    """None if the two spaces are this environment's, else what differs (for data made
    elsewhere: a Minari dataset must have these spaces to train a bcpilot policy)."""
    problems = []
    for what, got, want in (
        ("observation", observation, observation_space()),
        ("action", action, action_space()),
    ):
        if not isinstance(got, spaces.Box):
            problems.append(f"{what} space is {got}, expected {want}")
        elif got.shape != want.shape:
            problems.append(f"{what} space has shape {got.shape}, expected {want.shape}")
        elif not (np.array_equal(got.low, want.low) and np.array_equal(got.high, want.high)):
            problems.append(
                f"{what} space bounds are [{got.low.tolist()}, {got.high.tolist()}], "
                f"expected [{want.low.tolist()}, {want.high.tolist()}]"
            )
    return "; ".join(problems) if problems else None
