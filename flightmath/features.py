"""The paper's 12-D, direction-invariant state (SPEC.md section 2, eq. 7-11).

==== ============ ====== ==============================================
idx  name         unit   meaning
==== ============ ====== ==============================================
0    pitch_n      1      theta / pi                         (in [-0.5, 0.5])
1    roll_n       1      phi / (2 pi)                       (in [-0.5, 0.5])
2    roll_rate    rad/s  phi_dot   (Euler-angle derivative, not p)
3    pitch_rate   rad/s  theta_dot (Euler-angle derivative, not q)
4    yaw_rate     rad/s  psi_dot   (Euler-angle derivative, not r)
5-7  wp_i_{x,y,z} 1      unit vector to waypoint i, body frame (eq. 8)
8-10 wp_n_{x,y,z} 1      unit vector to waypoint i+1, body frame
11   dist_i_n     1      ||Delta'_i|| / d, d = the track's leg length
==== ============ ====== ==============================================

Body frame: x forward, y right wing, z down. The same functions build the
state in flight (companion) and from logs (training); nothing else may.

**The previous stick** (issue 19's lever "state that carries the pilot's dynamics"; a
departure from the paper, docs/likeness.md): a network may also take the stick that was
being flown when the frame was observed, u_(k-1) = [aileron, elevator, rudder], as inputs
12-14 (``with_previous_stick``; feature spec ``FEATURE_VERSION_PREVIOUS_STICK``). A
dataset built with ``DatasetConfig.previous_stick`` reads it from the vehicle's
RC_CHANNELS; the companion feeds the policy's own last command.
"""

from __future__ import annotations

import math

import numpy as np

from .frames import rotation_rows

FEATURE_VERSION = "bcpilot-state-v1"
FEATURE_NAMES: tuple[str, ...] = (
    "pitch_n",
    "roll_n",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
    "wp_i_x",
    "wp_i_y",
    "wp_i_z",
    "wp_next_x",
    "wp_next_y",
    "wp_next_z",
    "dist_i_n",
)
FEATURE_UNITS: tuple[str, ...] = (
    "1",
    "1",
    "rad/s",
    "rad/s",
    "rad/s",
    "1",
    "1",
    "1",
    "1",
    "1",
    "1",
    "1",
)
ACTION_NAMES: tuple[str, ...] = ("aileron", "elevator", "rudder")
N_FEATURES = len(FEATURE_NAMES)
N_ACTIONS = len(ACTION_NAMES)
#: The state with the previous stick appended (module docstring).
FEATURE_VERSION_PREVIOUS_STICK = FEATURE_VERSION + "+previous-stick-v1"
PREVIOUS_STICK_NAMES: tuple[str, ...] = tuple(f"prev_{a}" for a in ACTION_NAMES)

#: Mirror about the aircraft's vertical plane: negate roll, roll rate, yaw rate
#: and the body-y component of both waypoint vectors (SPEC.md section 4).
MIRROR_STATE_SIGNS = np.array([1, -1, -1, 1, -1, 1, -1, 1, 1, -1, 1, 1], dtype=float)
#: u_aug = [-aileron, elevator, -rudder].
MIRROR_ACTION_SIGNS = np.array([-1, 1, -1], dtype=float)


def feature_spec(previous_stick: bool = False) -> dict:
    """What a checkpoint records so a mismatched runtime can be refused: the paper's 12-D
    state, or (``previous_stick``) that state and the previous stick (15 inputs)."""
    if previous_stick:
        return {
            "version": FEATURE_VERSION_PREVIOUS_STICK,
            "names": [*FEATURE_NAMES, *PREVIOUS_STICK_NAMES],
            "units": [*FEATURE_UNITS, *("1",) * N_ACTIONS],
            "actions": list(ACTION_NAMES),
        }
    return {
        "version": FEATURE_VERSION,
        "names": list(FEATURE_NAMES),
        "units": list(FEATURE_UNITS),
        "actions": list(ACTION_NAMES),
    }


def uses_previous_stick(spec: dict) -> bool:
    """Whether a recorded feature spec is the state with the previous stick."""
    return (spec or {}).get("version") == FEATURE_VERSION_PREVIOUS_STICK


def n_inputs(spec: dict) -> int:
    """How many inputs a network of feature spec ``spec`` takes (12 or 15)."""
    return N_FEATURES + (N_ACTIONS if uses_previous_stick(spec) else 0)


def with_previous_stick(x: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
    """The 15 inputs [x_t, u_(k-1)] from a state (12,) or batch (N, 12) and the stick
    being flown when it was observed, (3,) or (N, 3)."""
    return np.concatenate([np.asarray(x, float), np.asarray(u_prev, float)], axis=-1)


def feature_spec_mismatch(spec: dict) -> str | None:
    """None if ``spec`` equals one of this build's feature specs (the state, or the state
    with the previous stick: ``spec``'s version says which), else what differs."""
    ours = feature_spec(uses_previous_stick(spec))
    diffs = []
    for key, want in ours.items():
        got = spec.get(key)
        if got != want:
            diffs.append(f"{key}: checkpoint has {got!r}, runtime has {want!r}")
    return "; ".join(diffs) if diffs else None


def body_vector(
    rows: tuple[tuple[float, ...], ...],
    waypoint: tuple[float, float, float],
    position: tuple[float, float, float],
) -> tuple[float, float, float]:
    """T (w - p) (eq. 7-8) in Python floats: ``rows`` are T's (``frames.rotation_rows``),
    the two points three floats each. The one implementation of the waypoint vector; the
    numpy forms below call it. Sums are formed left to right, so they may differ from
    numpy's matrix product in the last bit (issue 18: within 1e-9 on recorded flights,
    tests/flightmath/test_features.py)."""
    dx = waypoint[0] - position[0]
    dy = waypoint[1] - position[1]
    dz = waypoint[2] - position[2]
    r0, r1, r2 = rows
    return (
        r0[0] * dx + r0[1] * dy + r0[2] * dz,
        r1[0] * dx + r1[1] * dy + r1[2] * dz,
        r2[0] * dx + r2[1] * dy + r2[2] * dz,
    )


def waypoint_vector_body(
    waypoint_enu: np.ndarray, position_enu: np.ndarray, t_global_to_body: np.ndarray
) -> np.ndarray:
    """Delta'_{j,t} = T (w_j - p_t)  (eq. 7-8), metres in the body frame."""
    return np.array(
        body_vector(
            np.asarray(t_global_to_body, float).tolist(),
            np.asarray(waypoint_enu, float).tolist(),
            np.asarray(position_enu, float).tolist(),
        )
    )


def state_floats(
    roll_rad: float,
    pitch_rad: float,
    euler_rates_rad_s: tuple[float, float, float],
    delta_i_body_m: tuple[float, float, float],
    delta_next_body_m: tuple[float, float, float],
    leg_m: float,
) -> np.ndarray:
    """x_t (eq. 11) from floats, as an array (``state_tuple``'s numbers)."""
    return np.array(
        state_tuple(
            roll_rad, pitch_rad, euler_rates_rad_s, delta_i_body_m, delta_next_body_m, leg_m
        )
    )


def state_tuple(
    roll_rad: float,
    pitch_rad: float,
    euler_rates_rad_s: tuple[float, float, float],
    delta_i_body_m: tuple[float, float, float],
    delta_next_body_m: tuple[float, float, float],
    leg_m: float,
) -> tuple[float, ...]:
    """x_t (eq. 11) from floats, as 12 floats: the one implementation of the state
    (``state_floats``, ``state_vector`` and ``build_state`` call it)."""
    xi, yi, zi = delta_i_body_m
    xn, yn, zn = delta_next_body_m
    n_i = math.sqrt(xi * xi + yi * yi + zi * zi)
    n_n = math.sqrt(xn * xn + yn * yn + zn * zn)
    ui = (xi / n_i, yi / n_i, zi / n_i) if n_i > 1e-9 else (1.0, 0.0, 0.0)
    un = (xn / n_n, yn / n_n, zn / n_n) if n_n > 1e-9 else (1.0, 0.0, 0.0)
    return (
        pitch_rad / math.pi,
        roll_rad / (2.0 * math.pi),
        euler_rates_rad_s[0],
        euler_rates_rad_s[1],
        euler_rates_rad_s[2],
        *ui,
        *un,
        n_i / leg_m,
    )


def state_vector(
    *,
    roll_rad: float,
    pitch_rad: float,
    roll_rate_rad_s: float,
    pitch_rate_rad_s: float,
    yaw_rate_rad_s: float,
    delta_i_body_m: np.ndarray,
    delta_next_body_m: np.ndarray,
    leg_m: float,
) -> np.ndarray:
    """x_t (eq. 11) from attitude, Euler-angle rates and body-frame waypoint vectors."""
    return state_floats(
        float(roll_rad),
        float(pitch_rad),
        (float(roll_rate_rad_s), float(pitch_rate_rad_s), float(yaw_rate_rad_s)),
        tuple(np.asarray(delta_i_body_m, float).tolist()),
        tuple(np.asarray(delta_next_body_m, float).tolist()),
        float(leg_m),
    )


def mirror_state(x: np.ndarray) -> np.ndarray:
    """Mirrored twin of a state or a batch (..., 12), or of the state with the previous
    stick (..., 15: the stick mirrored as an action). An involution."""
    x = np.asarray(x)
    if x.shape[-1] == N_FEATURES + N_ACTIONS:
        return x * np.concatenate([MIRROR_STATE_SIGNS, MIRROR_ACTION_SIGNS])
    return x * MIRROR_STATE_SIGNS


def mirror_action(u: np.ndarray) -> np.ndarray:
    """Mirrored twin of an action or a batch (..., 3). An involution."""
    return np.asarray(u) * MIRROR_ACTION_SIGNS


def nearest_ahead_index(
    waypoints_enu: np.ndarray, position_enu: np.ndarray, t_global_to_body: np.ndarray
) -> int | None:
    """The paper's rule (eq. 10): the nearest waypoint with positive body-x, or None."""
    d = (np.asarray(waypoints_enu) - position_enu) @ t_global_to_body.T
    ahead = np.flatnonzero(d[:, 0] > 0)
    if len(ahead) == 0:
        return None
    return int(ahead[np.argmin(np.linalg.norm(d[ahead], axis=1))])


def build_state(
    *,
    roll_rad: float,
    pitch_rad: float,
    yaw_rad: float,
    euler_rates_rad_s: tuple[float, float, float],
    position_enu: np.ndarray,
    wp_i_enu: np.ndarray,
    wp_next_enu: np.ndarray,
    leg_m: float,
    t_global_to_body: np.ndarray | None = None,
) -> np.ndarray:
    """x_t (eq. 11) from attitude, Euler rates, position and the two current waypoints.

    ``t_global_to_body`` is T(roll, pitch, yaw) (eq. 3) when the caller already
    has it; otherwise it is computed here. (The pipeline calls ``body_vector`` and
    ``state_floats`` with its floats directly.)
    """
    rows = (
        rotation_rows(roll_rad, pitch_rad, yaw_rad)
        if t_global_to_body is None
        else np.asarray(t_global_to_body, float).tolist()
    )
    p = np.asarray(position_enu, float).tolist()
    return state_floats(
        float(roll_rad),
        float(pitch_rad),
        tuple(float(r) for r in euler_rates_rad_s),
        body_vector(rows, np.asarray(wp_i_enu, float).tolist(), p),
        body_vector(rows, np.asarray(wp_next_enu, float).tolist(), p),
        float(leg_m),
    )
