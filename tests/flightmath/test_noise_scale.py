"""The state-sized stick noise's model (flightmath.noise_scale): a log variance linear in the
inputs' absolute values, fitted by Gaussian likelihood, on synthetic residuals of known size."""

import numpy as np
import pytest

from flightmath.noise_scale import LogVarianceModel, fit_axis, fit_log_variance


def _states(n=40_000, f=4, seed=0):
    return np.random.default_rng(seed).normal(0.0, 1.0, (n, f))


def test_a_known_log_linear_variance_is_recovered():
    x = _states()
    ax = np.abs(x)
    z = (ax - ax.mean(0)) / ax.std(0)
    b_true = np.log([0.06**2, 0.03**2])
    w_true = np.array([[0.8, 0.0, -0.4, 0.0], [0.0, 0.5, 0.0, 0.0]])
    sigma = np.exp(0.5 * (b_true + z @ w_true.T))
    r = sigma * np.random.default_rng(1).standard_normal(sigma.shape)
    m = fit_log_variance(r, x)
    np.testing.assert_allclose(m.weights, w_true, atol=0.03)
    np.testing.assert_allclose(m.intercept, b_true, atol=0.03)
    # the fitted sizes follow the true ones row by row (inside the clip range)
    np.testing.assert_allclose(np.median(m.sigma(x) / sigma, axis=0), 1.0, atol=0.02)


def test_a_constant_variance_gives_flat_weights_and_the_residuals_std():
    x = _states(20_000)
    r = np.random.default_rng(2).normal(0.0, [0.09, 0.004], (len(x), 2))
    m = fit_log_variance(r, x)
    assert np.abs(m.weights).max() < 0.05
    np.testing.assert_allclose(np.exp(0.5 * m.intercept), r.std(0), rtol=0.02)


def test_the_fit_is_never_worse_than_a_constant_variance():
    rng = np.random.default_rng(3)
    z = rng.normal(size=(500, 3))
    y = rng.exponential(size=500) * np.exp(z[:, 0])
    b, w = fit_axis(y, z, ridge=0.05)
    eta = b + z @ w
    const = np.log(y.mean())
    assert np.mean(y * np.exp(-eta) + eta) < np.mean(y / np.exp(const) + const)
    assert w[0] > 0.5  # the size grows with the input it grows with


def test_a_state_and_its_mirror_image_get_the_same_size_and_a_far_state_is_clipped():
    x = _states(5_000)
    r = np.exp(0.5 * np.abs(x[:, :1])) * np.random.default_rng(4).standard_normal((len(x), 1))
    m = fit_log_variance(r, x)
    probe = np.array([1.5, -0.3, 0.7, -2.0])
    np.testing.assert_array_equal(m.sigma(probe), m.sigma(-probe))
    lo, hi = np.exp(0.5 * m.log_var_range[0])
    assert m.sigma(np.array([1e6, 0.0, 0.0, 0.0]))[0] == pytest.approx(hi)
    assert lo < m.sigma(np.zeros(4))[0] < hi
    assert m.sigma(probe).shape == (1,) and m.sigma(x[:7]).shape == (7, 1)


def test_the_record_round_trips_and_a_bad_one_is_refused():
    x = _states(2_000)
    m = fit_log_variance(np.random.default_rng(5).normal(size=(len(x), 3)), x)
    back = LogVarianceModel.from_record(m.to_record())
    np.testing.assert_array_equal(back.sigma(x[:50]), m.sigma(x[:50]))
    rec = m.to_record()
    with pytest.raises(ValueError, match="exactly"):
        LogVarianceModel.from_record({**rec, "extra": 1})
    with pytest.raises(ValueError, match="exactly"):
        LogVarianceModel.from_record({k: v for k, v in rec.items() if k != "weights"})
    with pytest.raises(ValueError, match="shapes"):
        LogVarianceModel.from_record({**rec, "weights": rec["weights"][:2]})
    with pytest.raises(ValueError, match="finite"):
        LogVarianceModel.from_record({**rec, "intercept": [float("nan"), 0.0, 0.0]})
    with pytest.raises(ValueError, match="lo <= hi"):
        LogVarianceModel.from_record({**rec, "log_var_range": [[1.0, 0.0]] * 3})
    with pytest.raises(ValueError, match="abs_std"):
        LogVarianceModel.from_record({**rec, "abs_std": [0.0] * 4})


def test_bad_fit_inputs_are_named():
    x = _states(100)
    with pytest.raises(ValueError, match="do not match"):
        fit_log_variance(np.zeros((99, 3)), x)
    with pytest.raises(ValueError, match="at least 10"):
        fit_log_variance(np.zeros((5, 3)), x[:5])
    r = np.ones((100, 3))
    r[3, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        fit_log_variance(r, x)


def test_a_constant_input_and_a_zero_residual_axis_fit_without_error():
    x = _states(1_000)
    x[:, 2] = 0.5  # never moves
    r = np.c_[np.random.default_rng(6).normal(size=1_000), np.zeros(1_000)]
    m = fit_log_variance(r, x)
    assert np.all(np.isfinite(m.weights)) and np.all(np.isfinite(m.sigma(x)))
    assert m.sigma(x)[:, 1].max() < 1e-4  # an axis without residual gets (almost) no noise
