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
