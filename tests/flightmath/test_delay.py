"""Perception delay: one rule for a whole segment and for frame-by-frame flight."""

import numpy as np
import pytest

from flightmath.delay import DelayLine, check_delay, delayed_rows


def test_rows_at_10_hz_point_two_frames_back():
    t = np.round(np.arange(0.0, 1.0, 0.1), 3)  # stamps as ms / 1000 round them
    assert delayed_rows(t, 0.2, 0.1).tolist() == [-1, -1, 0, 1, 2, 3, 4, 5, 6, 7]
    assert delayed_rows(t, 0.0, 0.1).tolist() == list(range(10))  # no delay: the frame itself
    assert delayed_rows(t, 0.25, 0.1).tolist() == [-1, -1, -1, 0, 1, 2, 3, 4, 5, 6]


def test_a_lost_frame_leaves_no_state_of_the_right_age():
    t = np.array([0.0, 0.1, 0.2, 0.6, 0.7, 0.8, 0.9])
    # at 0.7 the state of 0.5 was lost: the latest older one (0.2) is too old
    assert delayed_rows(t, 0.2, 0.1).tolist() == [-1, -1, 0, -1, -1, 3, 4]
    assert delayed_rows(t, 0.2, 1.0).tolist() == [-1, -1, 0, 2, 2, 3, 4]


def test_the_line_frame_by_frame_is_the_segment_rule():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.choice([0.1, 0.1, 0.1, 0.2], size=200))
    t = np.round(t, 3)
    for delay in (0.0, 0.1, 0.2, 0.3, 0.55):
        line = DelayLine(delay)
        seen = [line.push(ti, i) for i, ti in enumerate(t)]
        rows = delayed_rows(t, delay, 10.0)
        want = np.where(rows >= 0, rows, 0)  # before the delay has passed: the first frame
        assert seen == want.tolist(), delay
    line.reset()
    assert line.push(5.0, "a") == "a"


def test_bad_delays_are_refused():
    for bad in (-0.1, 2.5, float("nan")):
        with pytest.raises(ValueError, match="perception delay"):
            check_delay(bad)
    with pytest.raises(ValueError):
        DelayLine(-1)


def test_a_jittered_delay_sees_the_nearest_frame_to_a_fresh_draw_each_frame():
    from flightmath.delay import JitteredDelayLine

    t = np.round(np.arange(0.0, 60.0, 0.1), 3)  # 10 Hz, 600 frames
    line = JitteredDelayLine((0.2, 0.3), trained_s=0.2)
    line.reset(np.random.default_rng(7))
    ages = np.array([ti - t[line.push(ti, i)] for i, ti in enumerate(t)])[3:]
    ages = np.round(ages, 3)
    # the expert's rule: a delay in 0.2-0.3 s is nearest the frame of 0.2 or of 0.3 s ago
    assert set(ages.tolist()) == {0.2, 0.3}
    assert 0.4 < np.mean(ages == 0.2) < 0.6
    # the same generator, the same choices; another, others
    again = JitteredDelayLine((0.2, 0.3), trained_s=0.2)
    again.reset(np.random.default_rng(7))
    assert [again.push(ti, i) for i, ti in enumerate(t)][3:] == [
        i - round(a * 10) for i, a in zip(range(3, len(t)), ages, strict=True)
    ]
    other = JitteredDelayLine((0.2, 0.3), trained_s=0.2)
    other.reset(np.random.default_rng(8))
    assert [other.push(ti, i) for i, ti in enumerate(t)] != [
        again.push(ti, i) for i, ti in enumerate(t)
    ]


def test_a_range_of_one_delay_is_the_fixed_delay_and_the_start_sees_the_first_frame():
    from flightmath.delay import JitteredDelayLine

    t = np.round(np.arange(0.0, 5.0, 0.1), 3)
    fixed, line = DelayLine(0.2), JitteredDelayLine((0.2, 0.2), trained_s=0.2)
    line.reset(np.random.default_rng(0))
    assert [line.push(ti, i) for i, ti in enumerate(t)] == [
        fixed.push(ti, i) for i, ti in enumerate(t)
    ]


def test_bad_delay_ranges_are_refused():
    from flightmath.delay import JitteredDelayLine, check_delay_range

    assert check_delay_range([0.2, 0.3], 0.2) == (0.2, 0.3)
    for bad, match in (((0.3, 0.2), "lo <= hi"), ((-0.1, 0.2), "lo <= hi"), ((0.1, 2.5), "lo <= hi"),
                       ((0.2,), "two numbers"), ("ab", "two numbers"), (None, "two numbers")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            check_delay_range(bad, 0.2)
    with pytest.raises(ValueError, match="does not contain the 0.2 s"):
        JitteredDelayLine((0.25, 0.3), trained_s=0.2)


def test_a_delay_between_frames_frame_by_frame_is_the_segment_rule():
    """``InterpolatedDelayLine`` and ``interpolated_rows`` agree on irregular stamps with lost
    frames and waypoint switches; a whole number of frames is the step rule."""
    from flightmath.delay import InterpolatedDelayLine, interpolated_rows

    rng = np.random.default_rng(4)
    t = np.round(np.cumsum(rng.choice([0.1, 0.1, 0.1, 0.2, 0.098, 0.103], size=300)), 3)
    key = np.cumsum(rng.random(300) < 0.05)
    values = rng.normal(size=(300, 2))
    for delay in (0.15, 0.25, 0.27, 0.3):
        line = InterpolatedDelayLine(delay)
        seen = np.array([line.push(ti, values[i], key[i]) for i, ti in enumerate(t)])
        j0, j1, w = interpolated_rows(t, delay, 10.0, key)
        ok = j0 >= 0
        want = values[j0[ok]] + w[ok, None] * (values[j1[ok]] - values[j1[ok] * 0 + j0[ok]])
        np.testing.assert_allclose(seen[ok], want, atol=1e-12, err_msg=str(delay))
        assert np.all(seen[~ok] == values[0])  # before the delay has passed: the first frame
        assert 0 < np.mean(w > 0) and np.all((w >= 0) & (w <= 1))
        assert np.all(key[j0[ok]][w[ok] > 0] == key[j1[ok]][w[ok] > 0])  # never across a switch
    j0, j1, w = interpolated_rows(np.round(np.arange(0, 2, 0.1), 3), 0.2, 0.05)
    assert np.all(w == 0) and j0.tolist() == delayed_rows(np.round(np.arange(0, 2, 0.1), 3),
                                                          0.2, 0.05).tolist()  # fmt: skip
    j0, j1, w = interpolated_rows(np.round(np.arange(0, 2, 0.1), 3), 0.25, 0.05)
    assert j0[3:].tolist() == list(range(17)) and np.allclose(w[3:], 0.5)


def test_interpolating_angles_goes_the_short_way_round():
    from flightmath.delay import interpolate_states

    a = np.array([[0.45, 3.1, 1.0], [0.1, -3.0, 2.0]])
    b = np.array([[-0.45, -3.1, 2.0], [0.3, 3.0, 4.0]])
    out = interpolate_states(a, b, np.array([0.5, 0.25]), wrap_turns=(0,), wrap_rad=(1,))
    np.testing.assert_allclose(out[:, 0], [0.5, 0.15])
    np.testing.assert_allclose(out[:, 1], [np.pi, -3.0 - 0.25 * (2 * np.pi - 6.0)])
    np.testing.assert_allclose(out[:, 2], [1.5, 2.5])
    np.testing.assert_array_equal(interpolate_states(a, b, 0.0), a)
