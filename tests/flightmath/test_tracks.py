"""The paper's three task tracks (SPEC.md section 3): leg lengths, turn angles, mirror; and
the random training track (DAgger flights off the tasks)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from common.errors import ConfigError
from common.trackfile import load_track
from flightmath.tracks import TrackError, polygon_track, random_turns_track, zigzag_track


def test_task1_clockwise_pentagon():
    t, origin = load_track("configs/tracks/task1.yaml")
    assert t.closed and t.n_waypoints == 5 and t.leg_m == 15000.0
    np.testing.assert_allclose(t.leg_lengths_m(), 15000.0, atol=1e-6)
    # the start is a vertex: start -> w1 plus five lap legs, all 15 km, all right turns of 72 deg
    np.testing.assert_allclose(t.turn_angles_deg(), 72.0, atol=1e-9)
    np.testing.assert_allclose(t.waypoints_enu[:, 2], 1524.0)
    assert t.start_heading_rad == pytest.approx(0.0)  # heading north for the first waypoint
    np.testing.assert_allclose(t.waypoints_enu[-1], t.start_enu, atol=1e-9)  # lap closes at start
    assert (origin.lat_deg, origin.lon_deg) == (59.0, 18.0)


def test_task2_is_task1_mirrored_about_the_y_axis():
    t1, _ = load_track("configs/tracks/task1.yaml")
    t2, _ = load_track("configs/tracks/task2.yaml")
    np.testing.assert_allclose(t2.waypoints_enu, t1.waypoints_enu * [-1, 1, 1], atol=1e-9)
    np.testing.assert_allclose(t2.turn_angles_deg(), -72.0, atol=1e-9)  # first turn to the left
    np.testing.assert_allclose(t2.leg_lengths_m(), 15000.0, atol=1e-6)
    assert t2.closed


def test_task3_zigzag_from_the_papers_recurrence():
    t, _ = load_track("configs/tracks/task3.yaml")
    assert not t.closed and t.n_waypoints == 10 and t.leg_m == 10000.0
    legs = t.leg_lengths_m()
    np.testing.assert_allclose(legs, [10000.0 * 1.1**j for j in range(10)], rtol=1e-12)
    # alpha_j = 3, -6, 9, ..., -30 deg: the heading of leg j
    pts = np.vstack([t.start_enu, t.waypoints_enu])
    d = np.diff(pts[:, :2], axis=0)
    headings = np.degrees(np.arctan2(d[:, 0], d[:, 1]))
    np.testing.assert_allclose(headings, [(-1) ** j * 3 * (j + 1) for j in range(10)], atol=1e-9)
    # the turns needed: about 9, 15, 21, ... deg, alternating sides
    turns = t.turn_angles_deg()
    np.testing.assert_allclose(np.abs(turns), [6 * j + 3 for j in range(1, 10)], atol=1e-9)
    assert np.all(np.sign(turns[:-1]) == -np.sign(turns[1:]))


@given(
    n=st.integers(3, 12),
    leg=st.floats(100.0, 50000.0),
    hdg=st.floats(-180.0, 180.0),
    cw=st.booleans(),
)
def test_any_regular_polygon_closes_with_equal_legs_and_turns(n, leg, hdg, cw):
    t = polygon_track("p", n_sides=n, leg_m=leg, turn_deg=360.0 / n, alt_m=1000.0,
                      start_heading_deg=hdg, clockwise=cw)  # fmt: skip
    np.testing.assert_allclose(t.leg_lengths_m(), leg, rtol=1e-9)
    np.testing.assert_allclose(t.turn_angles_deg(), (1 if cw else -1) * 360.0 / n, atol=1e-6)
    m = t.mirrored()
    np.testing.assert_allclose(m.mirrored().waypoints_enu, t.waypoints_enu)
    np.testing.assert_allclose(m.turn_angles_deg(), -t.turn_angles_deg(), atol=1e-6)
    diff = (math.degrees(t.start_heading_rad) - hdg + 180.0) % 360.0 - 180.0
    assert abs(diff) < 1e-6


def test_impossible_tracks_fail_clearly(tmp_path):
    with pytest.raises(TrackError, match="do not close"):
        polygon_track("bad", n_sides=5, leg_m=1.0, turn_deg=70.0, alt_m=1.0)
    with pytest.raises(TrackError, match="n_waypoints"):
        zigzag_track("bad", n_waypoints=0, leg_m=1.0, alpha_step_deg=3, growth=1.1, alt_m=1)
    p = tmp_path / "t.yaml"
    p.write_text("name: x\ngenerator: polygon\n")
    with pytest.raises(ConfigError, match="polygon"):
        load_track(p)
    p.write_text(
        "name: x\ngenerator: polygon\npolygon: {n_sides: 5, leg_m: 1, turn_deg: 70, alt_m: 1}\n"
    )
    with pytest.raises(ConfigError, match=str(p)):
        load_track(p)


@given(seed=st.integers(0, 2**31 - 1))
def test_random_turns_draw_their_turns_and_legs_inside_the_ranges(seed):
    kw = dict(n_waypoints=12, leg_m=10000.0, leg_m_max=20000.0, turn_deg_min=10.0,
              turn_deg_max=80.0, alt_m=1524.0)  # fmt: skip
    t = random_turns_track("r", seed=seed, **kw)
    assert not t.closed and t.n_waypoints == 12 and t.leg_m == 10000.0
    legs = t.leg_lengths_m()
    assert legs[0] == pytest.approx(10000.0) and np.all(legs[1:] >= 10000.0 - 1e-6)
    assert np.all(legs[1:] <= 20000.0 + 1e-6)
    turns = np.abs(t.turn_angles_deg())
    assert len(turns) == 11 and np.all((turns >= 10.0 - 1e-9) & (turns <= 80.0 + 1e-9))
    assert np.all(t.waypoints_enu[:, 2] == 1524.0)
    again = random_turns_track("r", seed=seed, **kw)
    np.testing.assert_array_equal(again.waypoints_enu, t.waypoints_enu)  # one draw per seed


def test_random_turns_turn_both_ways_and_differ_by_seed():
    kw = dict(n_waypoints=40, leg_m=1.0, leg_m_max=1.0, turn_deg_min=30.0, turn_deg_max=30.0,
              alt_m=0.0)  # fmt: skip
    turns = random_turns_track("r", seed=1, **kw).turn_angles_deg()
    np.testing.assert_allclose(np.abs(turns), 30.0, atol=1e-9)  # a fixed size: only the side
    assert 5 < (turns > 0).sum() < 34  # both sides, at even odds (39 draws)
    other = random_turns_track("r", seed=2, **kw).turn_angles_deg()
    assert not np.array_equal(np.sign(turns), np.sign(other))
    with pytest.raises(TrackError, match="leg_m"):
        random_turns_track("bad", seed=0, **{**kw, "leg_m_max": 0.5})
    with pytest.raises(TrackError, match="turn_deg"):
        random_turns_track("bad", seed=0, **{**kw, "turn_deg_max": 200.0})


def _old_random_turns(seed, n_waypoints, leg_m, leg_m_max, turn_deg_min, turn_deg_max, alt_m):
    """The draw as written before ``reverse_share`` existed (its default must not move)."""
    rng = np.random.default_rng(seed)
    p, heading, wps = np.array([0.0, 0.0, alt_m]), 0.0, []
    for j in range(n_waypoints):
        lam = leg_m
        if j:
            turn = rng.uniform(turn_deg_min, turn_deg_max) * (1.0 if rng.random() < 0.5 else -1.0)
            heading += math.radians(turn)
            lam = rng.uniform(leg_m, leg_m_max)
        p = p + lam * np.array([math.sin(heading), math.cos(heading), 0.0])
        wps.append(p.copy())
    return np.array(wps)


@pytest.mark.parametrize("seed", [0, 7, 12100])
def test_reverse_share_sets_how_often_a_turn_reverses_the_last(seed):
    kw = dict(n_waypoints=60, leg_m=10000.0, leg_m_max=20000.0, turn_deg_min=10.0,
              turn_deg_max=80.0, alt_m=1524.0)  # fmt: skip
    plain = random_turns_track("r", seed=seed, **kw)
    np.testing.assert_array_equal(plain.waypoints_enu, _old_random_turns(seed, **kw))
    zig = random_turns_track("r", seed=seed, reverse_share=1.0, **kw).turn_angles_deg()
    assert np.all(np.sign(zig[1:]) == -np.sign(zig[:-1]))  # every turn reverses: a zig-zag
    assert np.all((np.abs(zig) >= 10.0 - 1e-9) & (np.abs(zig) <= 80.0 + 1e-9))
    same = random_turns_track("r", seed=seed, reverse_share=0.0, **kw).turn_angles_deg()
    assert np.all(np.sign(same) == np.sign(same[0]))  # every turn to the first one's side
    # the sizes are the same draws whatever the sides
    np.testing.assert_allclose(np.abs(zig), np.abs(plain.turn_angles_deg()), atol=1e-9)
    mostly = random_turns_track("r", seed=seed, reverse_share=0.8, **kw).turn_angles_deg()
    reversed_ = np.sign(mostly[1:]) == -np.sign(mostly[:-1])
    assert 0.6 < reversed_.mean() < 0.97
    with pytest.raises(TrackError, match="reverse_share"):
        random_turns_track("bad", seed=seed, reverse_share=1.5, **kw)


def test_the_reversing_training_track_file_is_a_zigzag_of_random_turns():
    t, _ = load_track("configs/tracks/train_reversing_turns.yaml")
    turns = t.turn_angles_deg()
    assert t.name == "train_reversing_turns" and t.n_waypoints == 10 and not t.closed
    assert np.all(np.sign(turns[1:]) == -np.sign(turns[:-1]))
    base, _ = load_track("configs/tracks/train_random_turns.yaml")
    np.testing.assert_allclose(np.abs(turns), np.abs(base.turn_angles_deg()), atol=1e-9)


def test_the_training_track_file_draws_from_its_seed(tmp_path):
    base, _ = load_track("configs/tracks/train_random_turns.yaml")
    assert base.name == "train_random_turns" and base.n_waypoints == 10 and not base.closed
    text = open("configs/tracks/train_random_turns.yaml").read().replace("seed: 0", "seed: 7")
    p = tmp_path / "t.yaml"
    p.write_text(text)
    other, _ = load_track(p)
    assert not np.array_equal(other.waypoints_enu, base.waypoints_enu)
