"""Position/velocity smoothing with a constant-velocity Kalman filter (filterpy's, or its
lean twin: the same operations, bit for bit).

The state is [east, north, up, v_east, v_north, v_up] (m, m/s). Measurements
are position and velocity as reported by the vehicle (LOCAL_POSITION_NED),
at whatever rate and latency the link gives. ``predict_to`` extrapolates to
another timestamp (the attitude's) without changing the filter.

With clean measurements (``position_sigma_m`` small) the filter's gain is
near one and the estimate stays within centimetres of the measurement, so it
does not distort a noise-free state.
"""

from __future__ import annotations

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
    to filterpy on recorded flights). filterpy stays the reference (``reference=True``)."""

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


class PositionEstimator:
    """Kalman-filtered position and velocity in the local ENU frame."""

    def __init__(self, config: EstimatorConfig | None = None, *, reference: bool = False) -> None:
        """``reference``: run filterpy's KalmanFilter itself instead of ``LeanKalmanFilter``
        (the same numbers, slower)."""
        self.config = config or EstimatorConfig()
        if reference:
            # imported here: filterpy pulls in scipy.stats (about 1.2 s a process start)
            from filterpy.kalman import KalmanFilter

            self._kf = KalmanFilter(dim_x=6, dim_z=6)
        else:
            self._kf = LeanKalmanFilter(6)
        self._kf.H = np.eye(6)
        self._kf.R = np.diag(
            [self.config.position_sigma_m**2] * 3 + [self.config.velocity_sigma_m_s**2] * 3
        )
        self._t_s: float | None = None
        self._model_dt_s: float | None = None  # F and Q are rebuilt only when dt changes
        self._last_z: np.ndarray | None = None
        self._predict_dt_s: float | None = None
        self._predict_f: np.ndarray | None = None

    @property
    def initialised(self) -> bool:
        return self._t_s is not None

    @property
    def t_s(self) -> float | None:
        return self._t_s

    def update(self, t_s: float, position_enu: np.ndarray, velocity_enu: np.ndarray) -> None:
        """Fuse one measurement taken at time ``t_s`` (s). Out-of-order samples are ignored."""
        z = np.concatenate([np.asarray(position_enu, float), np.asarray(velocity_enu, float)])
        if not np.all(np.isfinite(z)):
            return
        if (
            self.config.skip_repeated
            and self._last_z is not None
            and np.array_equal(z, self._last_z)
        ):
            return
        self._last_z = z
        t_s = t_s - self.config.measurement_delay_s
        if self._t_s is None:
            self._kf.x = z.reshape(6, 1).copy()
            self._kf.P = self._kf.R.copy()
            self._t_s = t_s
            return
        # Vehicle times are whole milliseconds: round away float noise (0.1 vs
        # 0.10000000000000009) so F and Q are built once, not every frame.
        dt = round(t_s - self._t_s, 6)
        if dt < 0:
            return
        if dt > 0:
            if dt != self._model_dt_s:
                self._kf.F = _transition(dt)
                self._kf.Q = _process_noise(dt, self.config.accel_sigma_m_s2)
                self._model_dt_s = dt
            self._kf.predict()
        self._kf.update(z.reshape(6, 1))
        self._t_s = t_s

    def predict_to(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(position, velocity) extrapolated to ``t_s`` without changing the filter."""
        if self._t_s is None:
            raise RuntimeError("PositionEstimator.predict_to before any measurement")
        x = self._kf.x.reshape(6)
        dt = t_s - self._t_s
        if dt != 0:
            if dt != self._predict_dt_s:  # the same dt frame after frame: build F once
                self._predict_f = _transition(dt)
                self._predict_dt_s = dt
            x = self._predict_f @ x
        return x[0:3].copy(), x[3:6].copy()
