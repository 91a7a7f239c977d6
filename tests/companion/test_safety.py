"""Nothing bad reaches the vehicle: sanitising, PWM range, the watchdog."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from companion.safety import ActionCounters, Watchdog, action_to_pwm, sanitize_action


def test_bad_outputs_become_neutral_and_are_counted():
    c = ActionCounters()
    for bad in ([np.nan, 0, 0], [0, np.inf, 0], [0.1, 0.2], "left", None, np.zeros((1, 3))):
        u, why = sanitize_action(bad, c)
        np.testing.assert_array_equal(u, [0, 0, 0])
        assert why
    assert c.replaced_non_finite == 2 and c.replaced == 6 and c.clipped == 0


def test_finite_out_of_range_is_clipped_and_counted():
    c = ActionCounters()
    u, why = sanitize_action([1.5, -3.0, 0.2], c)
    np.testing.assert_array_equal(u, [1.0, -1.0, 0.2])
    assert why is None and c.clipped == 1 and c.replaced == 0


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=4))
def test_pwm_is_always_in_range(values):
    u, _ = sanitize_action(values, ActionCounters())
    pwm = action_to_pwm(u)
    assert all(isinstance(p, int) and 1000 <= p <= 2000 for p in pwm)


def test_pwm_values():
    assert action_to_pwm(np.array([0.0, 1.0, -1.0])) == (1500, 2000, 1000)


def test_watchdog():
    w = Watchdog(heartbeat_loss_s=2.0, stale_attitude_s=0.5, now_s=0.0)
    assert not w.check_stale(0.4) and not w.heartbeat_lost(1.9)
    assert w.check_stale(0.6) and not w.check_stale(0.7)  # reported once
    assert w.stale and w.attitude(0.8) and not w.stale
    w.heartbeat(1.0)
    assert not w.heartbeat_lost(2.9) and w.heartbeat_lost(3.1)
    assert w.stale_events == 1 and math.isclose(w.silence_s(1.0), 0.2)


def test_envelope_monitor_counts_each_entry_once_per_limit():
    from companion.config import EnvelopeConfig
    from companion.safety import EnvelopeMonitor

    mon = EnvelopeMonitor(EnvelopeConfig(max_bank_deg=60, max_pitch_deg=30, alt_band_m=500), 1524)
    r = math.radians
    assert mon.check(0.0, r(10), r(2), 1524) == []
    new = mon.check(0.1, r(70), r(2), 1524)
    assert new == ["bank 70 deg beyond the limit of 60"]
    assert mon.check(0.2, r(-75), r(2), 1524) == []  # still outside: one event
    assert mon.check(0.3, r(20), r(-35), 2100) == ["pitch 35 deg beyond the limit of 30",
                                                   "altitude 576 m from the track beyond the limit of 500"]  # fmt: skip
    mon.check(0.4, r(-61), r(0), 1524)  # bank again, after coming back
    assert mon.events == {"bank": 2, "pitch": 1, "altitude": 1}
    assert mon.first["kind"] == "bank" and mon.first["t_s"] == 0.1
    assert mon.check(0.5, math.nan, r(0), 1524) == []  # a bad sample is no breach


@pytest.mark.parametrize(
    "kw, match",
    [({"protect": "yes"}, "protect"), ({"max_bank_deg": 0}, "max_bank_deg"),
     ({"max_pitch_deg": 91}, "max_pitch_deg"), ({"alt_band_m": -1}, "alt_band_m"),
     ({"recovery_mode": "HOVER"}, "not an ArduPlane mode")],
)  # fmt: skip
def test_envelope_config_rejects_nonsense(kw, match):
    from companion.config import EnvelopeConfig

    with pytest.raises(ValueError, match=match):
        EnvelopeConfig(**kw)
