"""The in-process JSBSim vehicle: trim, stick signs, determinism, crash, reset, modifiers."""

import math
from dataclasses import replace

import numpy as np
import pytest

from common.errors import ConfigError
from sim_bridge.aircraft import AircraftConfig, load_aircraft
from sim_bridge.vehicle import InitialCondition, Vehicle, VehicleError


@pytest.fixture(scope="module")
def f16():
    return Vehicle(load_aircraft("f16"))


def _hold(v, u, seconds, dt_s=0.1):
    s = v.state()
    for _ in range(int(round(seconds / dt_s))):
        s = v.step(u, dt_s)
    return s


def test_trimmed_start_state(f16):
    s = f16.reset()
    assert s.t_s == 0.0
    assert s.alt_m == pytest.approx(1524.0, abs=1.0)
    assert s.airspeed_m_s == pytest.approx(500 * 0.514444, rel=1e-3)
    assert np.linalg.norm(s.enu_m[:2]) < 1e-3  # starts at the origin
    assert s.vel_enu_m_s[1] > 250 and abs(s.vel_enu_m_s[0]) < 1  # heading north
    assert 0.2 < s.throttle < 0.6 and s.crashed is None


def test_hands_off_minute_is_stable(f16):
    f16.reset()
    s = _hold(f16, [0, 0, 0], 60.0)
    assert s.crashed is None
    assert abs(s.alt_m - 1524.0) < 150.0
    assert s.t_s == pytest.approx(60.0, abs=1e-6)


@pytest.mark.parametrize("name", ["f16", "f15"])
@pytest.mark.parametrize(("axis", "rate_attr"), [(0, "p_rad_s"), (1, "q_rad_s"), (2, "r_rad_s")])
def test_positive_stick_moves_the_project_way(name, axis, rate_attr):
    """+aileron rolls right, +elevator pitches up, +rudder yaws right (SPEC.md section 2)."""
    v = Vehicle(load_aircraft(name))
    for sign in (1.0, -1.0):
        v.reset()
        u = [0.0, 0.0, 0.0]
        u[axis] = 0.4 * sign
        s = _hold(v, u, 0.3)
        assert math.copysign(1.0, getattr(s, rate_attr)) == sign
        assert abs(getattr(s, rate_attr)) > math.radians(0.2)


def test_f15_responds_clearly_differently():
    rates = {}
    for name in ("f16", "f15"):
        v = Vehicle(load_aircraft(name))
        rates[name] = math.degrees(_hold(v, [0.5, 0, 0], 1.0).p_rad_s)
    assert rates["f16"] > 1.5 * rates["f15"] > 0


def test_same_sticks_same_flight(f16):
    rng = np.random.default_rng(3)
    sticks = rng.uniform(-0.3, 0.3, size=(50, 3))
    runs = []
    for _ in range(2):
        f16.reset()
        runs.append([f16.step(u, 0.1).enu_m.copy() for u in sticks])
    np.testing.assert_array_equal(np.array(runs[0]), np.array(runs[1]))


def test_step_size_independent_of_call_pattern(f16):
    """Ten 0.1 s steps equal one 1.0 s step: the FDM step is fixed."""
    f16.reset()
    a = _hold(f16, [0.1, 0.05, 0], 1.0).enu_m
    f16.reset()
    b = f16.step([0.1, 0.05, 0], 1.0).enu_m
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_nan_and_out_of_range_stick_are_clipped(f16):
    f16.reset()
    s = f16.step([float("nan"), 5.0, -7.0], 0.1)
    assert s.u == (0.0, 1.0, -1.0)


def test_dive_crashes_and_stops(f16):
    f16.reset()
    s = _hold(f16, [0, -1, 0], 30.0)
    assert s.crashed is not None and "floor" in s.crashed
    t = s.t_s
    assert f16.step([0, 0, 0], 1.0).t_s == t  # stepping stops
    s = f16.reset()
    assert s.crashed is None and s.t_s == 0.0


def test_reset_to_new_condition(f16):
    s = f16.reset(InitialCondition(heading_deg=90.0, alt_m=3000.0))
    assert s.vel_enu_m_s[0] > 250 and s.alt_m == pytest.approx(3000.0, abs=1.0)
    f16.reset(InitialCondition())


def test_modifiers_change_response():
    base = load_aircraft("f16")
    weak = replace(base, stick_gain=replace(base.stick_gain, aileron=0.5))
    p = [math.degrees(_hold(Vehicle(a), [0.5, 0, 0], 1.0).p_rad_s) for a in (base, weak)]
    assert p[1] < 0.7 * p[0]
    heavy = Vehicle(replace(base, added_mass_kg=1500.0))
    assert heavy.fdm["inertia/weight-lbs"] > Vehicle(base).fdm["inertia/weight-lbs"] + 3000


def test_bad_configs_fail_clearly(tmp_path):
    with pytest.raises(ConfigError, match="unknown aircraft 'nope'"):
        load_aircraft("nope")
    p = tmp_path / "x.yaml"
    p.write_text("name: x\njsbsim_model: f16\nstick_gainz: {}\n")
    with pytest.raises(ConfigError, match="stick_gainz"):
        load_aircraft(p)
    p.write_text("name: x\njsbsim_model: f16\nstick_gain: {aileron: -1}\n")
    with pytest.raises(ConfigError, match="aileron"):
        load_aircraft(p)
    with pytest.raises(VehicleError, match="did not load"):
        Vehicle(AircraftConfig(name="x", jsbsim_model="no_such_model"))


def test_impossible_trim_names_the_condition():
    with pytest.raises(VehicleError, match="trim failed.*100 KCAS"):
        Vehicle(load_aircraft("f16"), InitialCondition(airspeed_kcas=100.0, alt_m=19000.0))


def test_fuel_freeze_keeps_the_mass():
    frozen = Vehicle(load_aircraft("f16"))
    burning = Vehicle(replace(load_aircraft("f16"), fuel_freeze=False))
    for v in (frozen, burning):
        _hold(v, [0, 0, 0], 20.0)
    assert frozen.fdm["propulsion/total-fuel-lbs"] == 3000.0
    assert burning.fdm["propulsion/total-fuel-lbs"] < 2990.0
