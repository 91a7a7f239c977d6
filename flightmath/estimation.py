"""Position/velocity smoothing with a constant-velocity Kalman filter.

Three implementations of the one filter, chosen by ``PositionEstimator(kalman=...)``:

- ``"axes"`` (the default): the filter as the three independent two-state filters it is.
  H is the identity, R diagonal, and F and Q couple each axis's position only with its own
  velocity, so a covariance that starts diagonal never couples two axes: the 6-state
  filter is exactly three (position, velocity) filters. Each is written out in Python
  floats (2 x 2 inverse in closed form): the same equations as filterpy's, in another
  order, so the same numbers up to rounding (``tests/flightmath/test_estimation.py``
  holds it to filterpy within 1e-9 on the feature rows of recorded flights, issue 18's
  rule for a faster filter), about 10x faster than the 6 x 6 numpy filter. Its three axes
  share one covariance and gain, and a settled covariance step is looked up, not
  recomputed: the same numbers bit for bit (``AxesKalmanFilter``).
- ``"lean"``: filterpy's ``predict`` and ``update``, the same numpy operations in the same
  order, bit for bit.
- ``"filterpy"``: filterpy's ``KalmanFilter`` itself, the reference.

The state is [east, north, up, v_east, v_north, v_up] (m, m/s). Measurements
are position and velocity as reported by the vehicle (LOCAL_POSITION_NED),
at whatever rate and latency the link gives. ``predict_to`` extrapolates to
another timestamp (the attitude's) without changing the filter.

With clean measurements (``position_sigma_m`` small) the filter's gain is
near one and the estimate stays within centimetres of the measurement, so it
does not distort a noise-free state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EstimatorConfig:
    """Noise model of the position filter."""

    position_sigma_m: float = 0.05
    """Expected standard deviation of a position measurement, m."""
    velocity_sigma_m_s: float = 0.05
    """Expected standard deviation of a velocity measurement, m/s."""
    accel_sigma_m_s2: float = 30.0
    """Process noise: unmodelled acceleration, m/s^2 (a fighter pulls ~9 g)."""
    measurement_delay_s: float = 0.0
    """Known age of a position fix when it is reported, s (a GPS's latency): the fix is
    fused at its reported time minus this, then predicted forward to the attitude."""
    skip_repeated: bool = True
    """Ignore a measurement identical to the previous one (a sample-and-hold GPS that is
    slower than the telemetry re-reports its last fix; fusing it again as new would pull
    the estimate back)."""


def _transition(dt_s: float) -> np.ndarray:
    f = np.eye(6)
    f[0:3, 3:6] = np.eye(3) * dt_s
    return f


def _process_noise(dt_s: float, accel_sigma: float) -> np.ndarray:
    # Discrete white-noise acceleration, per axis.
    q1 = np.array([[dt_s**4 / 4, dt_s**3 / 2], [dt_s**3 / 2, dt_s**2]]) * accel_sigma**2
    q = np.zeros((6, 6))
    for a in range(3):
        idx = [a, a + 3]
        q[np.ix_(idx, idx)] = q1
    return q


class LeanKalmanFilter:
    """filterpy's ``KalmanFilter.predict`` and ``update`` (no control input, alpha 1), the
    same numpy operations in the same order, without what they keep for inspection (the
    prior and posterior copies, a deep copy of z, the likelihood caches): so the same
    floating-point results, bit for bit (``tests/flightmath/test_estimation.py`` holds it
    to filterpy on recorded flights). filterpy stays the reference (``kalman="filterpy"``)."""

    def __init__(self, dim: int) -> None:
        self.x = np.zeros((dim, 1))
        self.P = np.eye(dim)
        self.F = np.eye(dim)
        self.Q = np.eye(dim)
        self.H = np.eye(dim)
        self.R = np.eye(dim)
        self._I = np.eye(dim)

    def predict(self) -> None:
        F = self.F
        self.x = np.dot(F, self.x)
        self.P = 1.0 * np.dot(np.dot(F, self.P), F.T) + self.Q  # filterpy's _alpha_sq = 1.0

    def update(self, z: np.ndarray) -> None:
        H, R, P = self.H, self.R, self.P
        y = z - np.dot(H, self.x)
        PHT = np.dot(P, H.T)
        S = np.dot(H, PHT) + R
        K = np.dot(PHT, np.linalg.inv(S))
        self.x = self.x + np.dot(K, y)
        I_KH = self._I - np.dot(K, H)
        self.P = np.dot(np.dot(I_KH, P), I_KH.T) + np.dot(np.dot(K, R), K.T)


class AxesKalmanFilter:
    """The 6-state constant-velocity filter as three (position, velocity) filters, one per
    axis, in Python floats: filterpy's predict (P = F P F' + Q) and update (Joseph form,
    P = (I - K H) P (I - K H)' + K R K'), with H = I and the 2 x 2 inverse in closed form.
    ``x`` is [e, n, u, v_e, v_n, v_u] like the matrix filters'.

    The three axes' covariances are one: they start equal (P = R), and predict and update
    do the same arithmetic on them with the same dt, Q and R (the measurements move only
    x), so the covariance and the gain are computed once for all three, the same numbers
    bit for bit. And a covariance does not depend on the measurements: with a steady dt it
    settles on a fixed point (or a short cycle) in floating point, so each step's result
    is kept by its input (``_steps``) and looked up, not recomputed: again the same
    numbers (``tests/flightmath/test_estimation.py`` holds this filter bit for bit to the
    per-axis arithmetic written out)."""

    _MAX_STEPS = 256
    """Covariance steps kept per model (dt); a settled filter uses one or two."""

    def __init__(self, r_position: float, r_velocity: float) -> None:
        self._rp, self._rv = float(r_position), float(r_velocity)
        self._x = [0.0] * 6
        # The 2 x 2 covariance of every axis, [[p_pp, p_pv], [p_vp, p_vv]], kept
        # unsymmetrised as the 6 x 6 filter keeps it.
        self._p = (self._rp, 0.0, 0.0, self._rv)
        self._dt = 0.0
        self._q = (0.0, 0.0, 0.0)
        self._steps: dict[tuple[float, ...], tuple[tuple[float, ...], tuple[float, ...]]] = {}
        self._predicted: dict[tuple[float, ...], tuple[float, ...]] = {}

    @property
    def x(self) -> np.ndarray:
        return np.array(self._x).reshape(6, 1)

    def axis_covariance(self) -> np.ndarray:
        """The (position, velocity) covariance of each axis (the same for all three), 2 x 2."""
        return np.array(self._p).reshape(2, 2)

    def reset(self, z: list[float]) -> None:
        """Start at measurement z with the measurement's covariance (P = R)."""
        self._x = list(z)
        self._p = (self._rp, 0.0, 0.0, self._rv)

    def set_model(self, dt_s: float, accel_sigma: float) -> None:
        s2 = accel_sigma**2
        self._dt = dt_s
        self._q = (dt_s**4 / 4 * s2, dt_s**3 / 2 * s2, dt_s**2 * s2)
        self._steps.clear()
        self._predicted.clear()

    def predict(self) -> None:
        dt, x = self._dt, self._x
        x[0] = x[0] + dt * x[3]
        x[1] = x[1] + dt * x[4]
        x[2] = x[2] + dt * x[5]
        p = self._p
        done = self._predicted.get(p)
        if done is None:
            q11, q12, q22 = self._q
            a11, a12, a21, a22 = p
            b11, b12 = a11 + dt * a21, a12 + dt * a22  # F P
            done = (b11 + b12 * dt + q11, b12 + q12, a21 + a22 * dt + q12, a22 + q22)
            if len(self._predicted) < self._MAX_STEPS:
                self._predicted[p] = done
        self._p = done

    def _gain(self, p: tuple[float, ...]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(K, the updated covariance) for the prior covariance ``p``."""
        rp, rv = self._rp, self._rv
        p11, p12, p21, p22 = p
        s11, s12, s21, s22 = p11 + rp, p12, p21, p22 + rv
        det = s11 * s22 - s12 * s21
        i11, i12, i21, i22 = s22 / det, -s12 / det, -s21 / det, s11 / det
        k11, k12 = p11 * i11 + p12 * i21, p11 * i12 + p12 * i22
        k21, k22 = p21 * i11 + p22 * i21, p21 * i12 + p22 * i22
        m11, m12, m21, m22 = 1.0 - k11, -k12, -k21, 1.0 - k22  # I - K
        c11, c12 = m11 * p11 + m12 * p21, m11 * p12 + m12 * p22  # (I - K) P
        c21, c22 = m21 * p11 + m22 * p21, m21 * p12 + m22 * p22
        post = (
            c11 * m11 + c12 * m12 + (k11 * k11 * rp + k12 * k12 * rv),
            c11 * m21 + c12 * m22 + (k11 * k21 * rp + k12 * k22 * rv),
            c21 * m11 + c22 * m12 + (k21 * k11 * rp + k22 * k12 * rv),
            c21 * m21 + c22 * m22 + (k21 * k21 * rp + k22 * k22 * rv),
        )
        return (k11, k12, k21, k22), post

    def update(self, z: list[float]) -> None:
        p = self._p
        step = self._steps.get(p)
        if step is None:
            step = self._gain(p)
            if len(self._steps) < self._MAX_STEPS:
                self._steps[p] = step
        (k11, k12, k21, k22), self._p = step
        x = self._x
        for a in range(3):
            yp, yv = z[a] - x[a], z[a + 3] - x[a + 3]
            x[a] = x[a] + (k11 * yp + k12 * yv)
            x[a + 3] = x[a + 3] + (k21 * yp + k22 * yv)

    def predict_to(self, dt_s: float) -> tuple[list[float], list[float]]:
        x = self._x
        if dt_s == 0:
            return x[0:3], x[3:6]
        return [x[0] + dt_s * x[3], x[1] + dt_s * x[4], x[2] + dt_s * x[5]], x[3:6]


class _MatrixFilter:
    """filterpy's KalmanFilter or its lean twin behind ``AxesKalmanFilter``'s interface."""

    def __init__(self, kf, r_position: float, r_velocity: float) -> None:
        self._kf = kf
        kf.H = np.eye(6)
        kf.R = np.diag([r_position] * 3 + [r_velocity] * 3)
        self._predict_dt_s: float | None = None
        self._predict_f: np.ndarray | None = None

    @property
    def x(self) -> np.ndarray:
        return self._kf.x

    def reset(self, z: list[float]) -> None:
        self._kf.x = np.array(z).reshape(6, 1)
        self._kf.P = self._kf.R.copy()

    def set_model(self, dt_s: float, accel_sigma: float) -> None:
        self._kf.F = _transition(dt_s)
        self._kf.Q = _process_noise(dt_s, accel_sigma)

    def predict(self) -> None:
        self._kf.predict()

    def update(self, z: list[float]) -> None:
        self._kf.update(np.array(z).reshape(6, 1))

    def predict_to(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        x = self._kf.x.reshape(6)
        if dt_s != 0:
            if dt_s != self._predict_dt_s:  # the same dt frame after frame: build F once
                self._predict_f = _transition(dt_s)
                self._predict_dt_s = dt_s
            x = self._predict_f @ x
        return x[0:3], x[3:6]


KALMAN_FILTERS = ("axes", "lean", "filterpy")
"""``PositionEstimator(kalman=...)``: the per-axis float filter (default), filterpy's
operations in numpy (bit for bit), filterpy itself (the reference)."""


class PositionEstimator:
    """Kalman-filtered position and velocity in the local ENU frame."""

    def __init__(self, config: EstimatorConfig | None = None, *, kalman: str = "axes") -> None:
        """``kalman``: which implementation of the filter (``KALMAN_FILTERS``): the same
        filter, to rounding ("axes") or bit for bit ("lean", "filterpy")."""
        self.config = config or EstimatorConfig()
        rp, rv = self.config.position_sigma_m**2, self.config.velocity_sigma_m_s**2
        if kalman == "axes":
            self._kf = AxesKalmanFilter(rp, rv)
        elif kalman == "lean":
            self._kf = _MatrixFilter(LeanKalmanFilter(6), rp, rv)
        elif kalman == "filterpy":
            # imported here: filterpy pulls in scipy.stats (about 1.2 s a process start)
            from filterpy.kalman import KalmanFilter

            self._kf = _MatrixFilter(KalmanFilter(dim_x=6, dim_z=6), rp, rv)
        else:
            raise ValueError(f"kalman={kalman!r}: use one of {', '.join(KALMAN_FILTERS)}")
        self.kalman = kalman
        self._t_s: float | None = None
        self._model_dt_s: float | None = None  # F and Q are rebuilt only when dt changes
        self._last_z: list[float] | None = None

    @property
    def initialised(self) -> bool:
        return self._t_s is not None

    @property
    def t_s(self) -> float | None:
        return self._t_s

    def update(self, t_s: float, position_enu, velocity_enu) -> None:
        """Fuse one measurement taken at time ``t_s`` (s). Out-of-order samples are ignored."""
        e, n, u = position_enu
        ve, vn, vu = velocity_enu
        self.update_floats(t_s, e, n, u, ve, vn, vu)

    def update_floats(
        self, t_s: float, e: float, n: float, u: float, ve: float, vn: float, vu: float
    ) -> None:
        """``update`` with the six components as numbers (position m, velocity m/s, ENU)."""
        z = [float(e), float(n), float(u), float(ve), float(vn), float(vu)]
        isfinite = math.isfinite
        if not (isfinite(z[0]) and isfinite(z[1]) and isfinite(z[2]) and isfinite(z[3])
                and isfinite(z[4]) and isfinite(z[5])):  # fmt: skip
            return
        if self.config.skip_repeated and z == self._last_z:
            return
        self._last_z = z
        t_s = t_s - self.config.measurement_delay_s
        if self._t_s is None:
            self._kf.reset(z)
            self._t_s = t_s
            return
        # Vehicle times are whole milliseconds: round away float noise (0.1 vs
        # 0.10000000000000009) so F and Q are built once, not every frame.
        dt = round(t_s - self._t_s, 6)
        if dt < 0:
            return
        if dt > 0:
            if dt != self._model_dt_s:
                self._kf.set_model(dt, self.config.accel_sigma_m_s2)
                self._model_dt_s = dt
            self._kf.predict()
        self._kf.update(z)
        self._t_s = t_s

    def predict_to(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(position, velocity) extrapolated to ``t_s`` without changing the filter."""
        pos, vel = self.predict_floats(t_s)
        return np.array(pos), np.array(vel)  # floats in, float64 out

    def predict_floats(self, t_s: float) -> tuple[list[float], list[float]]:
        """``predict_to`` as two lists of three numbers (the same values)."""
        if self._t_s is None:
            raise RuntimeError("PositionEstimator.predict_to before any measurement")
        pos, vel = self._kf.predict_to(t_s - self._t_s)
        if not isinstance(pos, list):  # the matrix filters give arrays
            pos, vel = pos.tolist(), vel.tolist()
        return pos, vel
