"""Behaviour metrics (flightmath.behaviour) on synthetic signals with known answers."""

import math

import numpy as np
import pytest
from scipy.stats import wasserstein_distance

from flightmath import behaviour as bh
from flightmath.metrics import trajectory_deviation

DT = 0.1


def _step_sticks(n: int, switch: int, delay_s: float, size: float = 0.5, noise: float = 0.0,
                 seed: int = 0) -> np.ndarray:  # fmt: skip
    """Aileron held at 0.1, stepping by ``size`` ``delay_s`` after frame ``switch``."""
    rng = np.random.default_rng(seed)
    u = np.zeros((n, 3))
    u[:, 0] = 0.1
    u[switch + round(delay_s / DT) :, 0] += size
    return u + noise * rng.standard_normal((n, 3))


def test_identical_trajectories_have_zero_deviation():
    p = np.random.default_rng(1).normal(size=(200, 3)) * 1000
    assert trajectory_deviation(p, p.copy()) == 0.0


def test_switch_indices():
    np.testing.assert_array_equal(bh.switch_indices(np.array([0, 0, 1, 1, 1, 2, 3])), [2, 5, 6])


def test_trailing_mean_against_a_loop():
    x = np.random.default_rng(2).normal(size=(30, 2))
    ref = np.array([x[max(0, i - 4) : i + 1].mean(axis=0) for i in range(30)])
    np.testing.assert_allclose(bh.trailing_mean(x, 5), ref)


def test_a_response_delayed_by_half_a_second_is_half_a_second_later():
    t = np.arange(200) * DT
    early = bh.reaction_times_s(t, _step_sticks(200, 50, 0.3), [50])
    late = bh.reaction_times_s(t, _step_sticks(200, 50, 0.8), [50])
    assert late[0] - early[0] == pytest.approx(0.5)
    # with the tremor of the synthetic pilot (sigma 0.06) the difference holds too
    a = bh.reaction_times_s(t, _step_sticks(200, 50, 0.3, noise=0.06, seed=3), [50])
    b = bh.reaction_times_s(t, np.roll(_step_sticks(200, 50, 0.3, noise=0.06, seed=3), 5, 0), [50])
    assert b[0] - a[0] == pytest.approx(0.5)


def test_reaction_time_of_a_step_is_its_delay_plus_the_window_lag():
    """A step of 0.5 crosses 0.15 in the 5-frame trailing mean on its second frame."""
    t = np.arange(200) * DT
    assert bh.reaction_times_s(t, _step_sticks(200, 50, 0.3), [50])[0] == pytest.approx(0.4)


def test_no_response_tremor_alone_and_next_switch():
    t = np.arange(300) * DT
    calm = _step_sticks(300, 50, 0.0, size=0.0, noise=0.06, seed=4)
    assert np.isnan(bh.reaction_times_s(t, calm, [50])[0])  # tremor is not a response
    late = _step_sticks(300, 50, 6.0)  # after REACTION_MAX_S
    assert np.isnan(bh.reaction_times_s(t, late, [50])[0])
    # a response after the next switch belongs to that switch
    rt = bh.reaction_times_s(t, _step_sticks(300, 50, 2.0), [50, 60])
    assert np.isnan(rt[0]) and rt[1] == pytest.approx(1.1)
    assert np.isnan(bh.reaction_times_s(t, late, [2])[0])  # no held stick before frame 5


def _turn_bank(peak_deg: float, settled_deg: float, sign: float = 1.0) -> tuple:
    """Level 10 s, roll in over 2 s to ``peak_deg``, decay to ``settled_deg``, hold, roll out."""
    t = np.arange(0, 60, DT)
    b = np.zeros_like(t)
    m = (t >= 10) & (t < 12)
    b[m] = peak_deg * (t[m] - 10) / 2
    m = (t >= 12) & (t < 40)
    b[m] = settled_deg + (peak_deg - settled_deg) * np.exp(-(t[m] - 12) / 1.5)
    m = (t >= 40) & (t < 42)
    b[m] = settled_deg * (42 - t[m]) / 2
    return t, sign * np.radians(b)


def test_roll_overshoot_and_bank_of_a_known_turn():
    for sign in (1.0, -1.0):
        t, b = _turn_bank(70.0, 60.0, sign)
        assert len(bh.turn_segments(t, b)) == 1
        assert bh.roll_overshoots_deg(t, b)[0] == pytest.approx(10.0, abs=0.05)
        assert bh.turn_banks_deg(t, b)[0] == pytest.approx(60.0, abs=0.05)
    t, b = _turn_bank(60.0, 60.0)
    assert bh.roll_overshoots_deg(t, b)[0] == pytest.approx(0.0, abs=1e-9)


def test_short_or_shallow_banks_are_no_turns():
    t = np.arange(0, 30, DT)
    assert bh.turn_segments(t, np.radians(np.full_like(t, 15.0))) == []
    b = np.where((t > 5) & (t < 8), np.radians(45.0), 0.0)  # 3 s < TURN_MIN_S
    assert bh.turn_segments(t, b) == []
    assert bh.roll_overshoots_deg(t, b).size == 0


def test_turn_radius_of_a_circle():
    r, v, bank = 3000.0, 250.0, math.radians(60.0)
    t = np.arange(0, 40, DT)
    w = v / r
    p = np.c_[r * np.cos(w * t), r * np.sin(w * t), np.full_like(t, 1500.0)]
    radii = bh.turn_radii_m(t, p, np.full_like(t, bank))
    assert radii.shape == (1,) and radii[0] == pytest.approx(r, rel=1e-3)


def test_wasserstein1_against_scipy_and_known_shift():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=300), rng.normal(0.3, 2.0, size=170)
    assert bh.wasserstein1(a, b) == pytest.approx(wasserstein_distance(a, b), rel=1e-12)
    assert bh.wasserstein1(a, a + 0.25) == pytest.approx(0.25)
    assert bh.wasserstein1(a, a.copy()) == 0.0
    assert math.isnan(bh.wasserstein1(a, []))
    u = rng.uniform(-1, 1, size=(100, 3))
    np.testing.assert_allclose(bh.stick_wasserstein(u, u + [0.1, 0.0, -0.2]), [0.1, 0.0, 0.2])


def test_large_stick_share_and_roughness():
    u = np.zeros((10, 3))
    u[:3] = [0.5, 0.5, 0.0]  # norm 0.707 > 0.6
    u[3] = [0.6, 0.0, 0.0]  # exactly 0.6: not above
    assert bh.large_stick_share(u) == pytest.approx(0.3)
    saw = np.zeros((5, 3))
    saw[::2, 0] = 0.2
    np.testing.assert_allclose(bh.stick_roughness(saw), [0.2, 0.0, 0.0])


def test_flight_behaviour_collects_every_metric():
    t, b = _turn_bank(70.0, 60.0)
    n = len(t)
    k = np.zeros(n, int)
    k[100:] = 1
    cols = {"t_s": t, "u": _step_sticks(n, 100, 0.3), "waypoint_k": k,
            "attitude_rad": np.c_[b, np.zeros(n), np.zeros(n)],
            "position_enu_m": np.c_[250.0 * t, np.zeros(n), np.zeros(n)]}  # fmt: skip
    out = bh.flight_behaviour(cols)
    assert out["reaction_s"] == [pytest.approx(0.4)]
    assert out["roll_overshoot_deg"] == [pytest.approx(10.0, abs=0.05)]
    assert len(out["turn_bank_deg"]) == len(out["turn_radius_m"]) == 1
    assert len(out["roughness"]) == 3
    assert out["altitude_spread_m"] == 0.0  # level at 0 m throughout


def test_altitude_spread_of_a_known_oscillation():
    """A height oscillating +-A about any level has standard deviation A / sqrt(2)."""
    t = np.arange(0, 200, DT)
    alt = 1500.0 + 40.0 * np.sin(2 * np.pi * t / 20.0)
    assert bh.altitude_spread_m(alt) == pytest.approx(40.0 / math.sqrt(2), rel=1e-3)
    assert bh.altitude_spread_m(alt + 300.0) == pytest.approx(bh.altitude_spread_m(alt))
    assert math.isnan(bh.altitude_spread_m(np.array([1500.0])))


# ---------------------------------------------------------------------------
# AR(1) texture fit (the sampling policy's noise model)
# ---------------------------------------------------------------------------


def _ar1(n, rho, sigma, seed):
    rng = np.random.default_rng(seed)
    rho, sigma = np.asarray(rho), np.asarray(sigma)
    x = np.zeros((n, len(rho)))
    x[0] = sigma * rng.standard_normal(len(rho))
    for k in range(1, n):
        x[k] = rho * x[k - 1] + sigma * np.sqrt(1 - rho**2) * rng.standard_normal(len(rho))
    return x


def test_fit_ar1_recovers_known_rho_and_sigma():
    r = _ar1(20000, [0.0, 0.7, -0.3], [0.1, 0.03, 0.005], seed=2)
    fit = bh.fit_ar1(r + [0.2, 0.0, -0.1], bh.consecutive(np.arange(len(r)) * DT))
    np.testing.assert_allclose(fit["rho"], [0.0, 0.7, -0.3], atol=0.03)
    np.testing.assert_allclose(fit["sigma"], [0.1, 0.03, 0.005], rtol=0.05)
    np.testing.assert_allclose(fit["mean"], [0.2, 0.0, -0.1], atol=0.01)  # bias removed
    assert fit["pairs"] == len(r) - 1


def test_fit_ar1_pairs_only_consecutive_frames_of_one_group():
    """Two smooth segments far apart: the jump between them is no frame-to-frame change."""
    a = _ar1(3000, [0.95], [0.1], seed=3) + 5.0
    b = _ar1(3000, [0.95], [0.1], seed=4) - 5.0
    r = np.vstack([a, b])
    t = np.concatenate([np.arange(3000), np.arange(3000)]) * DT  # time restarts: a reset
    group = np.repeat([0, 1], 3000)
    ok = bh.consecutive(t, group)
    assert not ok[0] and not ok[3000] and ok[1:3000].all() and ok[3001:].all()
    within = bh.fit_ar1(r - np.repeat([[5.0], [-5.0]], 3000, axis=0), ok)
    assert within["rho"][0] == pytest.approx(0.95, abs=0.02)
    # a gap in time also breaks the pairs
    t_gap = np.arange(6000) * DT
    t_gap[3000:] += 10.0
    assert not bh.consecutive(t_gap)[3000] and bh.consecutive(t_gap)[2999]


def test_fit_ar1_refuses_too_little_data():
    with pytest.raises(ValueError, match="at least 10"):
        bh.fit_ar1(np.zeros((5, 3)), np.ones(5, dtype=bool))
