"""The hand's first-order lag (flightmath.hand): one rule for the expert and the clone."""

import math

import numpy as np
import pytest

from flightmath.hand import FIRST_DT_S, HandLag, check_lag, lag_alpha


def test_a_step_is_followed_as_the_closed_form_says():
    hand = HandLag(0.15)
    t = 0.1 * np.arange(30)
    held = np.array([hand.push(ti, [1.0, -0.5, 0.0]).copy() for ti in t])
    k = np.arange(1, 31)  # the first frame counts as one control period
    np.testing.assert_allclose(held[:, 0], 1.0 - np.exp(-0.1 * k / 0.15), atol=1e-12)
    np.testing.assert_allclose(held[:, 1], -0.5 * (1.0 - np.exp(-0.1 * k / 0.15)), atol=1e-12)
    np.testing.assert_array_equal(held[:, 2], 0.0)


def test_irregular_stamps_and_a_lost_frame():
    hand = HandLag(0.1)
    hand.push(0.0, [1.0, 0.0, 0.0])
    first = 1 - math.exp(-FIRST_DT_S / 0.1)
    np.testing.assert_allclose(hand.held[0], first)
    hand.push(0.3, [1.0, 0.0, 0.0])  # 0.3 s since the last frame
    np.testing.assert_allclose(hand.held[0], first + (1 - math.exp(-3.0)) * (1 - first))
    before = hand.held.copy()
    hand.push(0.2, [5.0, 5.0, 5.0])  # a stamp going back moves nothing (dt = 0)
    np.testing.assert_array_equal(hand.held, before)


def test_no_lag_is_the_wanted_stick_and_reset_is_neutral():
    hand = HandLag(0.0)
    np.testing.assert_array_equal(hand.push(0.0, [0.3, -0.2, 0.1]), [0.3, -0.2, 0.1])
    assert lag_alpha(0.1, 0.0) == 1.0
    hand = HandLag(0.2)
    hand.push(0.0, [1.0, 1.0, 1.0])
    hand.reset()
    np.testing.assert_array_equal(hand.held, 0.0)
    np.testing.assert_allclose(hand.push(5.0, [1.0, 1.0, 1.0]), 1 - math.exp(-0.5))


def test_a_bad_wanted_stick_passes_and_leaves_the_hand():
    hand = HandLag(0.1)
    hand.push(0.0, [0.5, 0.5, 0.5])
    before = hand.held.copy()
    bad = hand.push(0.1, [np.nan, 0.0, 0.0])
    assert np.isnan(bad[0])
    np.testing.assert_array_equal(hand.held, before)
    assert hand.push(0.2, [0.1, 0.2]).shape == (2,)  # the wrong shape: passed on, not held
    np.testing.assert_array_equal(hand.held, before)


@pytest.mark.parametrize("bad", [-0.01, 2.5, float("nan"), float("inf"), "x", None])
def test_bad_lags_are_refused(bad):
    with pytest.raises(ValueError, match="hand lag"):
        check_lag(bad)
    with pytest.raises(ValueError, match="hand lag"):
        HandLag(bad)
