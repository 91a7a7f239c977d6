"""d-bar (eq. 12), d-bar tau* (eq. 13) and the bootstrap spread."""

import math

import numpy as np

from flightmath.metrics import (
    bootstrap_std,
    leave_one_out_deviation,
    mean_passing_distance,
    trajectory_deviation,
)


def test_mean_passing_distance():
    assert mean_passing_distance(np.array([10.0, 20.0, 60.0])) == 30.0
    assert math.isnan(mean_passing_distance(np.array([])))


def test_trajectory_deviation_against_a_plain_loop():
    rng = np.random.default_rng(0)
    p, e = rng.normal(size=(50, 3)) * 100, rng.normal(size=(80, 3)) * 100
    ref = np.mean([min(np.linalg.norm(pi - ej) for ej in e) for pi in p])
    assert math.isclose(trajectory_deviation(p, e), ref, rel_tol=1e-12)
    assert trajectory_deviation(e, e) == 0.0


def test_leave_one_out():
    laps = [np.array([[0.0, 0, 0]]), np.array([[3.0, 4, 0]]), np.array([[6.0, 8, 0]])]
    np.testing.assert_allclose(leave_one_out_deviation(laps), [5.0, 5.0, 5.0])


def test_bootstrap_std_matches_standard_error():
    rng = np.random.default_rng(1)
    v = rng.normal(0, 10, 400)
    se = v.std(ddof=1) / math.sqrt(v.size)
    assert abs(bootstrap_std(v, rng=np.random.default_rng(2)) - se) < 0.15 * se
    assert math.isnan(bootstrap_std(np.array([1.0]), rng=rng))
