"""The synthetic expert: reproducible, human-like (delay, roll-then-pull), bounded, and
deciding from the state x_t only (so that a memoryless policy can clone it)."""

import dataclasses
import math

import numpy as np
import pytest

from common.config import from_dict
from common.errors import ConfigError
from companion.pilots.expert import ExpertConfig, ExpertPilot, HumanConfig, load_expert_config
from companion.pilots.perception import bearing_elevation, heading_frame, perceive
from flightmath.pipeline import StatePipeline
from flightmath.tracks import Track

ALT = 1524.0
# Heading north at the origin; the waypoint is 10 km ahead and 45 deg to the right.
TRACK = Track(
    "right",
    np.array([[7071.0, 7071.0, ALT], [7071.0, 20000.0, ALT]]),
    closed=False,
    leg_m=10000.0,
)


def _straight_frames(n, *, t0=0.0, heading=0.0, roll=0.0):
    """Frames of an aircraft flying straight at 250 m/s (the pilot's output is ignored)."""
    pipe = StatePipeline(TRACK)
    v = 250.0 * np.array([math.sin(heading), math.cos(heading), 0.0])
    out = []
    for i in range(n):
        t = t0 + 0.1 * i
        pipe.on_position(t, v * t + np.array([0, 0, ALT]), v)
        out.append(pipe.on_attitude(t, roll, 0.0, heading, 0.0, 0.0, 0.0))
    return out


def _pilot(**human):
    cfg = load_expert_config("f16")
    return ExpertPilot(dataclasses.replace(cfg, human=dataclasses.replace(cfg.human, **human)))


def test_same_seed_same_sticks_different_seed_different():
    frames = _straight_frames(60)

    def fly(seed):
        p = _pilot()
        p.reset(TRACK, rng=np.random.default_rng(seed))
        return np.array([p.act(f) for f in frames])

    np.testing.assert_array_equal(fly(3), fly(3))
    assert np.abs(fly(3) - fly(4)).max() > 1e-3


def test_reaction_delay_before_the_first_move():
    """A target that appears suddenly is acted on 0.2-0.3 s later, not at once."""
    p = _pilot(tremor=(0.0, 0.0, 0.0))
    # Step: wings level heading at the waypoint, then at t = 1 s the world jumps so
    # that the waypoint is 45 deg right. A delayed pilot keeps the old stick for >= 0.2 s.
    p.reset(TRACK, rng=np.random.default_rng(0))
    aligned = _straight_frames(10, heading=math.radians(45))
    jumped = _straight_frames(10, t0=1.0, heading=0.0)
    jumped = [dataclasses.replace(f, waypoint_k=0) for f in jumped]
    before = [p.act(f)[0] for f in aligned]
    after = [p.act(f)[0] for f in jumped]
    assert abs(after[0] - before[-1]) < 1e-6 and abs(after[1] - before[-1]) < 1e-6  # 0, 0.1 s
    assert after[3] > before[-1] + 0.05  # by 0.3 s the pilot is rolling right


def test_roll_then_pull():
    """Turn entry: the aileron moves first; the pull grows as the bank builds."""
    p = _pilot(tremor=(0.0, 0.0, 0.0), reaction_delay_s=(0.0, 0.0))
    p.reset(TRACK, rng=np.random.default_rng(0))
    level = p.decide(_straight_frames(1)[0])
    p.reset(TRACK, rng=np.random.default_rng(0))
    banked = p.decide(_straight_frames(1, roll=math.radians(55))[0])
    assert level[0] > 0.3 and level[1] < 0.02  # wings level: roll hard, hardly pull
    assert banked[1] > 0.05 and banked[1] > 3 * max(level[1], 0.0)  # banked: pull


def test_sticks_bounded_by_max_stick():
    cfg = dataclasses.replace(load_expert_config("f16"), max_stick=0.3)
    p = ExpertPilot(cfg)
    p.reset(TRACK, rng=np.random.default_rng(0))
    for f in _straight_frames(30, heading=math.pi):  # flying away: huge errors
        assert np.all(np.abs(p.decide(f)) <= 0.3 + 1e-12)


def test_config_errors_name_the_key():
    with pytest.raises(ConfigError, match="unknown key 'k_headng'"):
        from_dict(ExpertConfig, {"aircraft": "x", "k_headng": 1.0}, source="x.yaml")
    with pytest.raises(ConfigError, match="max_bank_deg"):
        from_dict(ExpertConfig, {"aircraft": "x", "max_bank_deg": 120.0})
    with pytest.raises(ValueError, match="reaction_delay_s"):
        HumanConfig(reaction_delay_s=(0.3, 0.2))


def test_practice_files_load():
    assert load_expert_config("f16").aircraft == "f16"
    f15 = load_expert_config("f15")
    assert f15.aircraft == "f15" and f15.k_bank > load_expert_config("f16").k_bank


def test_act_before_reset_is_an_error():
    with pytest.raises(RuntimeError, match="reset"):
        ExpertPilot(load_expert_config("f16")).act(_straight_frames(1)[0])


NORTH = Track("north", np.array([[0.0, 10000.0, ALT]]), closed=False, leg_m=10000.0)


def _banked_frame(course_err_deg, roll_deg, t_s=0.0):
    """At the origin, banked, with the waypoint (10 km north) course_err_deg to the right."""
    a = -math.radians(course_err_deg)  # course, from north
    pipe = StatePipeline(NORTH)
    pipe.on_position(t_s, np.array([0, 0, ALT]), 250.0 * np.array([math.sin(a), math.cos(a), 0]))
    return pipe.on_attitude(t_s, math.radians(roll_deg), 0.0, a, 0.0, 0.0, 0.0)


def test_holds_the_turn_bank_then_rolls_out_near_the_heading():
    cfg = load_expert_config("f16")
    p = ExpertPilot(cfg)
    bank = cfg.max_bank_deg
    p.reset(NORTH, rng=np.random.default_rng(0))
    assert abs(p.decide(_banked_frame(50.0, bank))[0]) < 0.05  # 50 deg to go: hold the bank
    p.reset(NORTH, rng=np.random.default_rng(0))
    assert p.decide(_banked_frame(1.0, bank))[0] < -0.3  # 1 deg to go: roll out
    p.reset(NORTH, rng=np.random.default_rng(0))
    assert p.decide(_banked_frame(-20.0, 0.0))[0] < -0.5  # wings level, 20 deg left: roll in hard


def test_decides_from_the_state_vector_only():
    """Two frames with the same x_t (and waypoint index) get the same stick, whatever else
    the frame carries: nothing the clone cannot see enters the decision."""
    cfg = load_expert_config("f16")
    f = _banked_frame(12.0, 20.0)
    other = dataclasses.replace(
        f, position_enu=f.position_enu + 500.0, velocity_enu=-f.velocity_enu, t_s=99.0
    )
    a, b = ExpertPilot(cfg), ExpertPilot(cfg)
    a.reset(NORTH, rng=np.random.default_rng(0))
    b.reset(NORTH, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(a.decide(f), b.decide(other))


def test_perception_reads_bearing_and_elevation_off_the_horizon():
    # Level, waypoint 30 deg right and 5 deg up, in the body frame.
    b, e = math.radians(30.0), math.radians(5.0)
    v_level = np.array([math.cos(e) * math.cos(b), math.cos(e) * math.sin(b), -math.sin(e)])
    assert np.allclose(bearing_elevation(v_level, 0.0, 0.0), (b, e))
    # The same direction seen from an aircraft rolled 40 deg and pitched 10 deg up:
    # rotate into the body frame with T_phi T_theta, the perception undoes it.
    roll, pitch = math.radians(40.0), math.radians(10.0)
    cf, sf, ct, st = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    t_phi = np.array([[1, 0, 0], [0, cf, sf], [0, -sf, cf]])
    t_theta = np.array([[ct, 0, -st], [0, 1, 0], [st, 0, ct]])
    v_body = t_phi @ t_theta @ v_level
    np.testing.assert_allclose(heading_frame(v_body, roll, pitch), v_level, atol=1e-12)
    assert np.allclose(bearing_elevation(v_body, roll, pitch), (b, e))


def test_perceive_matches_the_pipeline_geometry():
    """From a real frame: waypoint 10 km north, flying 20 deg left of it, banked 30 deg."""
    s = perceive(_banked_frame(20.0, 30.0).x)
    assert s.roll_rad == pytest.approx(math.radians(30.0), abs=1e-9)
    assert s.bearing_i_rad == pytest.approx(math.radians(20.0), abs=1e-6)
    assert s.elevation_i_rad == pytest.approx(0.0, abs=1e-6)
    assert s.dist_i_n == pytest.approx(1.0, abs=1e-9)
