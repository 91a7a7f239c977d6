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
