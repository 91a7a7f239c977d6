"""The filterpy position/velocity filter (flightmath.estimation)."""

import numpy as np
import pytest

from flightmath.estimation import EstimatorConfig, PositionEstimator


def _turning_track(t):
    # 250 m/s on a 3 km radius circle (about 2 g), climbing slowly.
    w = 250.0 / 3000.0
    pos = np.stack([3000 * np.sin(w * t), 3000 * np.cos(w * t), 1524 + 2.0 * t], axis=-1)
    vel = np.stack([250 * np.cos(w * t), -250 * np.sin(w * t), np.full_like(t, 2.0)], axis=-1)
    return pos, vel


def test_clean_measurements_are_not_distorted():
    est = PositionEstimator()
    t = np.arange(0, 60, 0.1)
    pos, vel = _turning_track(t)
    err = []
    for ti, p, v in zip(t, pos, vel, strict=True):
        est.update(ti, p, v)
        ep, ev = est.predict_to(ti)
        err.append(np.linalg.norm(ep - p))
    assert max(err) < 0.1  # metres: centimetre level on a 2 g turn


def test_noisy_measurements_are_smoothed_and_predicted_to_attitude_time():
    rng = np.random.default_rng(3)
    cfg = EstimatorConfig(position_sigma_m=3.0, velocity_sigma_m_s=0.5, accel_sigma_m_s2=20.0)
    est = PositionEstimator(cfg)
    t_gps = np.arange(0, 60, 0.2)  # 5 Hz GPS
    pos, vel = _turning_track(t_gps)
    raw, filt = [], []
    for ti, p, v in zip(t_gps, pos, vel, strict=True):
        est.update(ti, p + rng.normal(0, 3.0, 3), v + rng.normal(0, 0.5, 3))
        t_att = ti + 0.1  # attitude between two GPS fixes
        true_p, _ = _turning_track(np.array(t_att))
        ep, _ = est.predict_to(t_att)
        filt.append(np.linalg.norm(ep - true_p))
        raw.append(np.linalg.norm(p + rng.normal(0, 3.0, 3) - true_p))
    assert np.mean(filt[50:]) < 0.8 * np.mean(raw[50:])


def test_out_of_order_and_non_finite_samples_are_ignored():
    est = PositionEstimator()
    est.update(1.0, np.zeros(3), np.array([100.0, 0, 0]))
    est.update(0.5, np.full(3, 1e6), np.zeros(3))
    est.update(1.1, np.array([np.nan, 0, 0]), np.zeros(3))
    assert est.t_s == 1.0
    p, _ = est.predict_to(1.5)
    np.testing.assert_allclose(p, [50.0, 0, 0], atol=1e-9)


def test_predict_before_any_measurement_is_an_error():
    with pytest.raises(RuntimeError):
        PositionEstimator().predict_to(0.0)


def test_held_fix_is_not_fused_twice_and_latency_is_compensated():
    """A 5 Hz GPS reported at 10 Hz (sample-and-hold) 0.2 s late: skipping repeats and
    shifting fixes by the known delay keeps the estimate on the true track."""
    t = np.arange(0, 30, 0.1)
    pos, vel = _turning_track(t)

    def run(cfg):
        est, err = PositionEstimator(cfg), []
        for i, ti in enumerate(t):
            j = max(0, (i - 2) // 2 * 2)  # newest 5 Hz fix at least 0.2 s old
            est.update(ti, pos[j], vel[j])
            ep, _ = est.predict_to(ti)
            err.append(np.linalg.norm(ep - pos[i]))
        return np.mean(err[20:])

    naive = run(EstimatorConfig(skip_repeated=False))
    aware = run(EstimatorConfig(measurement_delay_s=0.2))
    assert aware < 1.0 < naive  # metres: ~50 m of lag when the delay is ignored


def _recorded_flight(tmp_path, config: str) -> list:
    """ATTITUDE and LOCAL_POSITION_NED of a real 40 s lockstep flight (bridge + companion)."""
    import sys
    from pathlib import Path

    tests = Path(__file__).resolve().parents[1]
    sys.path[:0] = [p for p in (str(tests), str(tests / "companion")) if p not in sys.path]
    from bridge_fixture import running_bridge
    from companion_proc import run_companion
    from pymavlink import mavutil

    tlog = tmp_path / "f.tlog"
    with running_bridge("--clock", "lockstep", "--mission", "configs/tracks/task2.yaml",
                        "--config", config, "--seed", "5") as (_b, port):  # fmt: skip
        r = run_companion("--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert",
                          "--mission-from-vehicle", "--duration", "40", "--record", str(tlog))  # fmt: skip
    assert r.returncode == 0, r.stderr
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    out = []
    while (m := log.recv_match(type=["ATTITUDE", "LOCAL_POSITION_NED"])) is not None:
        if m.get_srcSystem() == 1:
            out.append(m)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("config", ["configs/bridge/eval.yaml", "configs/bridge/realism.yaml"])
def test_the_fast_filters_give_filterpys_feature_rows_on_recorded_flights(tmp_path, config):
    """Issue 18: the lean and the per-axis Kalman filters against filterpy's on a real
    flight's messages, clean and with the bridge's GPS realism (noise, a slower
    sample-and-hold fix). The lean filter does filterpy's operations, so every feature row
    is equal bit for bit; the per-axis filter reorders them, and the rule for a faster
    filter is 1e-9 on every feature row."""
    from common.trackfile import load_track
    from flightmath.pipeline import StatePipeline

    msgs = _recorded_flight(tmp_path, config)
    track, _ = load_track("configs/tracks/task2.yaml")
    cfg = EstimatorConfig(position_sigma_m=3.0, velocity_sigma_m_s=0.5)  # the realism sigmas
    rows = {k: [] for k in ("filterpy", "lean", "axes", "per-axis arithmetic")}
    for kalman in rows:
        pipe = StatePipeline(track, cfg, kalman="axes" if kalman.startswith("per") else kalman)
        if kalman.startswith("per"):
            pipe.estimator = _per_axis_estimator(cfg)
        for m in msgs:
            if m.get_type() == "LOCAL_POSITION_NED":
                pipe.on_local_position_ned(m.time_boot_ms, m.x, m.y, m.z, m.vx, m.vy, m.vz)
            else:
                f = pipe.on_attitude_ms(m.time_boot_ms, m.roll, m.pitch, m.yaw,
                                        m.rollspeed, m.pitchspeed, m.yawspeed)  # fmt: skip
                if f is not None:
                    rows[kalman].append(np.concatenate([f.x, f.position_enu, f.velocity_enu]))
    ref, lean, axes = (np.array(rows[k]) for k in ("filterpy", "lean", "axes"))
    assert lean.shape == ref.shape == axes.shape and len(ref) > 350
    np.testing.assert_array_equal(lean, ref)
    assert np.abs(axes - ref).max() <= 1e-9
    np.testing.assert_array_equal(axes, np.array(rows["per-axis arithmetic"]))


def _noisy_run(kalman: str, seed: int = 3, skip_repeated: bool = True):
    rng = np.random.default_rng(seed)
    t = np.arange(0, 30, 0.1)
    pos, vel = _turning_track(t)
    cfg = EstimatorConfig(position_sigma_m=5.0, velocity_sigma_m_s=1.0, skip_repeated=skip_repeated)
    est, out = PositionEstimator(cfg, kalman=kalman), []
    for i, ti in enumerate(t):
        j = i - i % 2  # a sample-and-hold fix every other sample: repeats to skip
        zp, zv = pos[j] + rng.normal(0, 5, 3), vel[j] + rng.normal(0, 1, 3)
        rng_state = rng.bit_generator.state
        est.update(ti, zp, zv)
        if i % 2:
            rng.bit_generator.state = rng_state
        out.append(np.concatenate(est.predict_to(ti + 0.05)))
    return np.array(out), est


def test_lean_filter_matches_filterpy_on_noisy_samples():
    lean, _ = _noisy_run("lean")
    ref, _ = _noisy_run("filterpy")
    np.testing.assert_array_equal(lean, ref)


@pytest.mark.parametrize("skip_repeated", [True, False])
def test_axes_filter_matches_filterpy_to_rounding_on_noisy_samples(skip_repeated):
    """The per-axis filter is the 6-state filter split exactly: the same estimates to
    rounding, and the same covariance, which stays block diagonal per axis."""
    axes, a = _noisy_run("axes", skip_repeated=skip_repeated)
    ref, b = _noisy_run("filterpy", skip_repeated=skip_repeated)
    assert np.abs(axes - ref).max() <= 1e-9 * max(1.0, np.abs(ref).max())
    assert not np.array_equal(axes[5:], np.repeat(axes[5:6], len(axes) - 5, axis=0))  # it moves
    p_ref = b._kf._kf.P
    for ax in range(3):
        idx = [ax, ax + 3]
        np.testing.assert_allclose(a._kf.axis_covariance(), p_ref[np.ix_(idx, idx)],
                                   rtol=1e-9, atol=1e-12)  # fmt: skip
    off = p_ref.copy()
    for ax in range(3):
        off[np.ix_([ax, ax + 3], [ax, ax + 3])] = 0.0
    assert np.abs(off).max() <= 1e-12


class _PerAxisArithmetic:
    """The per-axis filter as it was written before its covariance was shared by the axes
    and its steps looked up (issue 18): each axis's 2 x 2 covariance and gain computed
    every step. The reference ``AxesKalmanFilter`` is held to bit for bit."""

    def __init__(self, r_position, r_velocity):
        self._rp, self._rv = float(r_position), float(r_velocity)
        self._x = [0.0] * 6
        self._p = [[self._rp, 0.0, 0.0, self._rv] for _ in range(3)]
        self._dt, self._q = 0.0, (0.0, 0.0, 0.0)

    def reset(self, z):
        self._x = list(z)
        self._p = [[self._rp, 0.0, 0.0, self._rv] for _ in range(3)]

    def set_model(self, dt_s, accel_sigma):
        s2 = accel_sigma**2
        self._dt, self._q = dt_s, (dt_s**4 / 4 * s2, dt_s**3 / 2 * s2, dt_s**2 * s2)

    def predict(self):
        dt, (q11, q12, q22), x = self._dt, self._q, self._x
        for a in range(3):
            x[a] = x[a] + dt * x[a + 3]
            a11, a12, a21, a22 = self._p[a]
            b11, b12 = a11 + dt * a21, a12 + dt * a22
            self._p[a] = [b11 + b12 * dt + q11, b12 + q12, a21 + a22 * dt + q12, a22 + q22]

    def update(self, z):
        rp, rv, x = self._rp, self._rv, self._x
        for a in range(3):
            p11, p12, p21, p22 = self._p[a]
            s11, s12, s21, s22 = p11 + rp, p12, p21, p22 + rv
            det = s11 * s22 - s12 * s21
            i11, i12, i21, i22 = s22 / det, -s12 / det, -s21 / det, s11 / det
            k11, k12 = p11 * i11 + p12 * i21, p11 * i12 + p12 * i22
            k21, k22 = p21 * i11 + p22 * i21, p21 * i12 + p22 * i22
            yp, yv = z[a] - x[a], z[a + 3] - x[a + 3]
            x[a] = x[a] + (k11 * yp + k12 * yv)
            x[a + 3] = x[a + 3] + (k21 * yp + k22 * yv)
            m11, m12, m21, m22 = 1.0 - k11, -k12, -k21, 1.0 - k22
            c11, c12 = m11 * p11 + m12 * p21, m11 * p12 + m12 * p22
            c21, c22 = m21 * p11 + m22 * p21, m21 * p12 + m22 * p22
            self._p[a] = [
                c11 * m11 + c12 * m12 + (k11 * k11 * rp + k12 * k12 * rv),
                c11 * m21 + c12 * m22 + (k11 * k21 * rp + k12 * k22 * rv),
                c21 * m11 + c22 * m12 + (k21 * k11 * rp + k22 * k12 * rv),
                c21 * m21 + c22 * m22 + (k21 * k21 * rp + k22 * k22 * rv),
            ]

    def predict_to(self, dt_s):
        x = self._x
        if dt_s == 0:
            return x[0:3], x[3:6]
        return [x[0] + dt_s * x[3], x[1] + dt_s * x[4], x[2] + dt_s * x[5]], x[3:6]


def _per_axis_estimator(cfg=None) -> PositionEstimator:
    est = PositionEstimator(cfg)
    est._kf = _PerAxisArithmetic(est.config.position_sigma_m**2, est.config.velocity_sigma_m_s**2)
    return est


@pytest.mark.parametrize("skip_repeated", [True, False])
def test_shared_covariance_and_its_lookup_change_no_bit(skip_repeated):
    """Issue 18: one covariance for the three axes, each step looked up once settled, gives
    the per-axis arithmetic's estimates bit for bit: on noisy samples at a steady rate, then
    at irregular intervals (the model rebuilt, the lookups dropped), and after a reset."""
    rng = np.random.default_rng(11)
    t = np.concatenate([np.arange(0, 30, 0.1), 30 + np.cumsum(rng.choice([0.05, 0.1, 0.2], 200))])
    pos, vel = _turning_track(t)
    cfg = EstimatorConfig(position_sigma_m=5.0, velocity_sigma_m_s=1.0, skip_repeated=skip_repeated)
    new, ref = PositionEstimator(cfg), _per_axis_estimator(cfg)
    out_new, out_ref = [], []
    for i, ti in enumerate(t):
        zp, zv = pos[i] + rng.normal(0, 5, 3), vel[i] + rng.normal(0, 1, 3)
        if i == 250:
            new._kf.reset(list(zp) + list(zv))
            ref._kf.reset(list(zp) + list(zv))
        for est, out in ((new, out_new), (ref, out_ref)):
            est.update(ti, zp, zv)
            out.append(np.concatenate(est.predict_to(ti + 0.05)))
    np.testing.assert_array_equal(np.array(out_new), np.array(out_ref))
    assert len(new._kf._steps) < 50  # it settled: the steps were looked up, not recomputed


def test_unknown_filter_is_named():
    with pytest.raises(ValueError, match="kalman='kf'.*axes, lean, filterpy"):
        PositionEstimator(kalman="kf")


def _numpy_state(f, track) -> np.ndarray:
    """Eq. 3-11 as numpy matrix products (the formulation before issue 18's float path):
    the reference the pipeline's float features are held to."""
    roll, pitch, yaw = f.attitude_rad
    cf, sf, ct, st, cp, sp = (np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch),
                              np.cos(yaw), np.sin(yaw))  # fmt: skip
    t_phi = np.array([[1.0, 0.0, 0.0], [0.0, cf, sf], [0.0, -sf, cf]])
    t_theta = np.array([[ct, 0.0, -st], [0.0, 1.0, 0.0], [st, 0.0, ct]])
    t_psi = np.array([[cp, sp, 0.0], [-sp, cp, 0.0], [0.0, 0.0, 1.0]])
    t0 = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    t = t_phi @ t_theta @ t_psi @ t0
    d_i = t @ (track.waypoint(f.waypoint_k) - f.position_enu)
    d_n = t @ (track.waypoint(f.waypoint_k + 1) - f.position_enu)
    return np.concatenate([[pitch / np.pi, roll / (2 * np.pi)], f.euler_rates_rad_s,
                           d_i / np.linalg.norm(d_i), d_n / np.linalg.norm(d_n),
                           [np.linalg.norm(d_i) / track.leg_m]])  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("config", ["configs/bridge/eval.yaml", "configs/bridge/realism.yaml"])
def test_the_float_features_match_numpy_matrix_products_on_recorded_flights(tmp_path, config):
    """Issue 18: the state is built in Python floats (``features.body_vector``,
    ``state_floats``, the sequencer's ``update_floats``), which reorders the sums of the
    matrix products; the rule for such a change is 1e-9 on every feature row of a recorded
    flight, against T = T_phi T_theta T_psi T0 and T (w - p) in numpy."""
    from common.trackfile import load_track
    from flightmath.pipeline import StatePipeline

    msgs = _recorded_flight(tmp_path, config)
    track, _ = load_track("configs/tracks/task2.yaml")
    pipe = StatePipeline(track)
    got, ref = [], []
    for m in msgs:
        if m.get_type() == "LOCAL_POSITION_NED":
            pipe.on_local_position_ned(m.time_boot_ms, m.x, m.y, m.z, m.vx, m.vy, m.vz)
        else:
            f = pipe.on_attitude_ms(m.time_boot_ms, m.roll, m.pitch, m.yaw,
                                    m.rollspeed, m.pitchspeed, m.yawspeed)  # fmt: skip
            if f is not None:
                got.append(f.x)
                ref.append(_numpy_state(f, track))
    got, ref = np.array(got), np.array(ref)
    assert len(got) > 350
    assert np.abs(got - ref).max() <= 1e-9
