"""The airspeed hold: direction, steady state on a first-order plant, anti-windup."""

import math

import pytest

from flightmath.throttle import AirspeedHold, AirspeedHoldConfig, fit_to_vehicle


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


def test_limits_bound_the_output_and_the_integral_does_not_wind_up_against_them():
    h = AirspeedHold(AirspeedHoldConfig(target_m_s=22.0, trim=0.5, min_throttle=0.2,
                                        max_throttle=0.75))  # fmt: skip
    outs = [h.update(t * 0.1, 5.0) for t in range(300)]  # far too slow for 30 s
    assert max(outs) == 0.75
    first_fast = h.update(30.1, 40.0)  # then far too fast: off the limit at once
    assert first_fast < 0.75
    assert min(h.update(30.2 + t * 0.1, 60.0) for t in range(300)) == 0.2


@pytest.mark.parametrize("bad", [dict(min_throttle=0.5, max_throttle=0.5),
                                 dict(trim=0.9, max_throttle=0.8), dict(min_throttle=-0.1)])  # fmt: skip
def test_bad_limits_are_refused(bad):
    with pytest.raises(ValueError, match="airspeed_hold"):
        AirspeedHoldConfig(target_m_s=20.0, **bad)


def test_fit_to_a_small_arduplane():
    """ArduPlane 4.5+ names (AIRSPEED_CRUISE, AIRSPEED_MIN/MAX) and the throttle params."""
    params = {"AIRSPEED_CRUISE": 22.0, "AIRSPEED_MIN": 10.0, "AIRSPEED_MAX": 30.0,
              "TRIM_THROTTLE": 45.0, "THR_MIN": 0.0, "THR_MAX": 80.0}  # fmt: skip
    fitted, notes = fit_to_vehicle(AirspeedHoldConfig(from_vehicle=True), params)
    assert (fitted.target_m_s, fitted.trim, fitted.min_throttle, fitted.max_throttle) == (
        22.0, 0.45, 0.0, 0.8)  # fmt: skip
    assert notes[0] == "target 22 m/s from AIRSPEED_CRUISE"


def test_fit_reads_older_names_clamps_the_target_and_keeps_an_explicit_one():
    old = {"TRIM_ARSPD_CM": 1500.0, "ARSPD_FBW_MIN": 18.0, "ARSPD_FBW_MAX": 25.0,
           "THR_MIN": -10.0}  # fmt: skip
    fitted, notes = fit_to_vehicle(AirspeedHoldConfig(from_vehicle=True), old)
    assert fitted.target_m_s == 18.0 and fitted.min_throttle == 0.0  # 15 m/s below FBW_MIN
    assert any("outside ARSPD_FBW_MIN..ARSPD_FBW_MAX" in n for n in notes)
    explicit, _ = fit_to_vehicle(AirspeedHoldConfig(target_m_s=21.0, from_vehicle=True), old)
    assert explicit.target_m_s == 21.0 and explicit.trim == 0.6  # no TRIM_THROTTLE: config's


def test_fit_without_an_airspeed_parameter_names_what_is_missing():
    with pytest.raises(ValueError, match="AIRSPEED_CRUISE, TRIM_ARSPD_CM"):
        fit_to_vehicle(AirspeedHoldConfig(from_vehicle=True), {"THR_MAX": 100.0})
