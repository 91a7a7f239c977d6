"""RCn_MIN / RCn_TRIM / RCn_MAX / RCn_REVERSED as ArduPlane applies them (issue 9 item 3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from flightmath.sticks import (
    ChannelCal,
    RcCalibration,
    pwm_to_stick,
    pwm_to_throttle,
    stick_to_pwm,
    throttle_to_pwm,
)


def _ardupilot_control_in(pwm: int, lo: int, trim: int, hi: int, rev: bool) -> float:
    """RC_Channel::pwm_to_angle_dz_trim with dead zone 0, divided by its high_in (4500),
    written out from ArduPilot's source independently of flightmath.sticks."""
    r_in = min(max(pwm, lo), hi)
    mul = -1 if rev else 1
    if r_in > trim and hi != trim:
        return mul * (r_in - trim) / (hi - trim)
    if r_in < trim and trim != lo:
        return mul * (r_in - trim) / (trim - lo)
    return 0.0


def test_default_is_the_projects_1000_to_2000():
    c = ChannelCal()
    for u in (-1.0, -0.3, 0.0, 0.25, 1.0, 7.0, math.nan):
        assert c.to_pwm(u) == stick_to_pwm(u)
    for pwm in (900, 1000, 1234, 1500, 1999, 2100):
        assert c.to_stick(pwm) == pwm_to_stick(pwm)


@pytest.mark.parametrize("lo, trim, hi, rev", [(1100, 1500, 1900, False), (982, 1513, 2006, True),
                                               (1000, 1600, 2000, False)])  # fmt: skip
def test_matches_ardupilot_for_every_pwm(lo, trim, hi, rev):
    c = ChannelCal(lo, trim, hi, rev)
    for pwm in range(900, 2101, 7):
        assert c.to_stick(pwm) == pytest.approx(_ardupilot_control_in(pwm, lo, trim, hi, rev))


@given(st.floats(-1, 1), st.integers(900, 1400), st.integers(1450, 1550), st.integers(1600, 2100),
       st.booleans())  # fmt: skip
def test_stick_round_trips_within_one_microsecond(u, lo, trim, hi, rev):
    c = ChannelCal(lo, trim, hi, rev)
    pwm = c.to_pwm(u)
    assert lo <= pwm <= hi
    half = (hi - trim) if (-u if rev else u) >= 0 else (trim - lo)
    assert abs(c.to_stick(pwm) - u) <= 0.5 / half + 1e-12


def test_full_deflection_reaches_the_calibrated_ends():
    c = ChannelCal(1100, 1520, 1900)
    assert (c.to_pwm(-1), c.to_pwm(0), c.to_pwm(1)) == (1100, 1520, 1900)
    r = ChannelCal(1100, 1520, 1900, reversed=True)
    assert (r.to_pwm(-1), r.to_pwm(1)) == (1900, 1100)


@pytest.mark.parametrize("lo, trim, hi", [(1500, 1500, 1500), (1100, 1950, 1900), (700, 1500, 1900),
                                          (1100, 1500, math.nan), (1900, 1500, 1100),
                                          (1100, 1050, 1900)])  # fmt: skip
def test_impossible_calibrations_are_refused(lo, trim, hi):
    with pytest.raises(ValueError, match="calibration"):
        ChannelCal(lo, trim, hi)


@pytest.mark.parametrize("lo, trim, hi", [(1000, 1000, 2000), (1100, 1900, 1900)])
def test_trim_at_an_end_is_what_ardupilot_accepts(lo, trim, hi):
    """ArduPilot's rule is min < max with trim in [min, max]; plane.parm leaves RC3_TRIM =
    RC3_MIN. Such a channel reads like ArduPilot's, the zero-width side reading 0."""
    c = ChannelCal(lo, trim, hi)
    assert not c.centred
    for pwm in range(900, 2101, 13):
        assert c.to_stick(pwm) == pytest.approx(_ardupilot_control_in(pwm, lo, trim, hi, False))


def test_a_stock_throttle_calibration_is_usable_but_a_stick_without_centre_is_named():
    stock = {"RC3_MIN": 1000, "RC3_TRIM": 1000, "RC3_MAX": 2000}  # plane.parm
    cal = RcCalibration.from_params(stock)
    assert cal.throttle == ChannelCal(1000, 1000, 2000) and cal.stick_problems() == []
    bad = RcCalibration.from_params({**stock, "RC2_MIN": 1100, "RC2_TRIM": 1100, "RC2_MAX": 1900})
    (problem,) = bad.stick_problems()
    assert problem.startswith("RC2 (elevator): trim 1100 us") and "RC2_TRIM" in problem


def _ardupilot_range_in(pwm: int, lo: int, hi: int, rev: bool) -> float:
    """RC_Channel::pwm_to_range_dz with dead zone 0, over its high_in, from ArduPilot's source."""
    r_in = min(max(pwm, lo), hi)
    if rev:
        r_in = hi - (r_in - lo)
    return (r_in - lo) / (hi - lo)


@pytest.mark.parametrize("lo, trim, hi, rev", [(1000, 1000, 2000, False), (1100, 1100, 1900, True),
                                               (982, 1500, 2006, False)])  # fmt: skip
def test_throttle_maps_from_min_to_max_as_ardupilot_reads_it(lo, trim, hi, rev):
    c = ChannelCal(lo, trim, hi, rev)
    for pwm in range(900, 2101, 11):
        assert c.to_throttle(pwm) == pytest.approx(_ardupilot_range_in(pwm, lo, hi, rev))
    for t in np.linspace(0, 1, 21):
        assert c.to_throttle(c.throttle_to_pwm(t)) == pytest.approx(t, abs=0.5 / (hi - lo) + 1e-12)
    assert c.throttle_to_pwm(math.nan) == (hi if rev else lo)  # idle
    assert (c.throttle_to_pwm(-1), c.throttle_to_pwm(2)) == ((hi, lo) if rev else (lo, hi))


def test_default_throttle_mapping_is_the_projects():
    c = ChannelCal()
    for t in (0.0, 0.123, 0.5, 0.55, 1.0):
        assert c.throttle_to_pwm(t) == throttle_to_pwm(t)
    for pwm in (900, 1000, 1550, 2000, 2100):
        assert c.to_throttle(pwm) == pwm_to_throttle(pwm)


def test_from_params_and_back():
    params = {"RC1_MIN": 1100, "RC1_TRIM": 1510, "RC1_MAX": 1900, "RC1_REVERSED": 0,
              "RC2_REVERSED": 1, "RC4_TRIM": 1450}  # fmt: skip
    cal = RcCalibration.from_params(params)
    assert cal.aileron == ChannelCal(1100, 1510, 1900, False)
    assert cal.elevator == ChannelCal(reversed=True)  # only reversal: project range
    assert cal.rudder == ChannelCal(1100, 1450, 1900, False)  # ArduPilot defaults for the rest
    assert cal.throttle == ChannelCal()
    assert RcCalibration.from_params(cal.to_params()) == cal
    with pytest.raises(ValueError, match="RC2"):
        RcCalibration.from_params({"RC2_MIN": 1600, "RC2_TRIM": 1500, "RC2_MAX": 1900})


def test_vector_and_scalar_forms_agree():
    cal = RcCalibration(ChannelCal(1100, 1510, 1900), ChannelCal(1000, 1500, 2000, True),
                        ChannelCal(), ChannelCal(1200, 1480, 1800))  # fmt: skip
    pwm = np.array([[1100, 1500, 1800], [1700, 1234, 1480], [2000, 900, 1300]])
    vec = cal.pwm_to_sticks(pwm)
    for row, out in zip(pwm, vec, strict=True):
        assert list(out) == [c.to_stick(p) for c, p in zip(cal.sticks, row, strict=True)]


@given(
    pwm=st.lists(st.one_of(st.floats(0, 70000), st.just(math.nan), st.just(math.inf)),
                 min_size=3, max_size=30),
    trim_at=st.sampled_from(["centre", "min", "max"]),
    rev=st.booleans(),
)  # fmt: skip
def test_the_column_form_is_to_stick_bit_for_bit(pwm, trim_at, rev):
    """Issue 18: ``pwm_to_sticks`` works a column at a time in numpy; every value must be
    ``to_stick``'s, bit for bit (NaN, out-of-range and a zero-width side included)."""
    trim = {"centre": 1490.0, "min": 1100.0, "max": 1900.0}[trim_at]
    cal = RcCalibration(ChannelCal(1100, trim, 1900, rev), ChannelCal(1000, 1500, 2000, not rev),
                        ChannelCal(), ChannelCal(1200, 1480, 1800))  # fmt: skip
    rows = np.array(pwm[: len(pwm) // 3 * 3]).reshape(-1, 3)
    vec = cal.pwm_to_sticks(rows)
    ref = np.array([[c.to_stick(p) for c, p in zip(cal.sticks, row, strict=True)] for row in rows])
    assert vec.shape == ref.shape
    assert vec.tobytes() == ref.tobytes()  # -0.0 and 0.0 told apart too
