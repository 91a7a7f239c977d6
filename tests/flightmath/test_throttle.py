"""The airspeed hold: direction, steady state on a first-order plant, anti-windup."""

import math

import pytest

from flightmath.throttle import AirspeedHold, AirspeedHoldConfig


def test_more_throttle_when_slow_less_when_fast():
    h = AirspeedHold(AirspeedHoldConfig(target_m_s=200.0))
    assert h.update(0.0, 180.0) > 0.6 and AirspeedHold(h.cfg).update(0.0, 220.0) < 0.6


def test_reaches_the_target_on_a_simple_plant():
    """v' = (k throttle - drag(v)) on a made-up plant: the integral removes the offset."""
    h = AirspeedHold(AirspeedHoldConfig(target_m_s=220.0))
    v, dt = 250.0, 0.25
    for i in range(4000):
        thr = h.update(i * dt, v)
        v += dt * (40.0 * thr - 0.1 * (v - 0.0) + 2.0)
    assert v == pytest.approx(220.0, abs=0.5) and 0.0 < thr < 1.0


def test_integral_does_not_wind_up_while_saturated_and_bad_readings_are_ignored():
    h = AirspeedHold(AirspeedHoldConfig(target_m_s=300.0))
    for i in range(200):
        assert h.update(i * 0.25, 100.0) == 1.0  # far too slow: full throttle
    # once fast enough it comes off full throttle at once, not after unwinding 50 s
    assert h.update(50.25, 320.0) < 1.0
    assert h.update(50.5, math.nan) == h.throttle
    with pytest.raises(ValueError, match="target_m_s"):
        AirspeedHoldConfig(target_m_s=-1.0)
