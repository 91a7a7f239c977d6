"""Dynamics randomisation (issue 20): an aircraft family whose episodes each fly a variant
drawn from their seed (``sim_bridge.aircraft.draw_variant``), through the frame core and
the bridge process."""

import math
import re
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from common.errors import ConfigError
from sim_bridge.aircraft import Randomisation, draw_variant, load_aircraft
from sim_bridge.config import BridgeConfig
from sim_bridge.counters import Rejects
from sim_bridge.frame import FrameCore, initial_condition
from sim_bridge.vehicle import LB_KG

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bridge_fixture import bridge_stderr, start_bridge, stop_bridge  # noqa: E402


def test_a_variant_is_drawn_from_the_seed_inside_the_ranges():
    fam = load_aircraft("f16_randomised")
    r = fam.randomise
    a, b, c = draw_variant(fam, 7), draw_variant(fam, 7), draw_variant(fam, 8)
    assert a == b and a != c  # the same seed, the same variant; another seed, another
    variants = [draw_variant(fam, s) for s in range(200)]
    for v in variants:
        assert v.randomise is None and v.name == fam.name and v.jsbsim_model == "f16"
        assert r.aileron[0] <= v.stick_gain.aileron <= r.aileron[1]
        assert r.elevator[0] <= v.stick_gain.elevator <= r.elevator[1]
        assert r.rudder[0] <= v.stick_gain.rudder <= r.rudder[1]
        assert r.added_mass_kg[0] <= v.added_mass_kg <= r.added_mass_kg[1]
    ail = sorted(v.stick_gain.aileron for v in variants)
    assert ail[0] < r.aileron[0] + 0.05 and ail[-1] > r.aileron[1] - 0.05  # spans the range
    # The heavy F-16, a transfer target, lies outside the family.
    heavy = load_aircraft("f16_heavy_sluggish")
    assert heavy.stick_gain.aileron < r.aileron[0] and heavy.stick_gain.elevator < r.elevator[0]
    assert heavy.added_mass_kg > r.added_mass_kg[1]


def test_ranges_multiply_the_gains_and_add_to_the_mass_and_only_given_ones_are_drawn():
    base = replace(load_aircraft("f16"), stick_gain=load_aircraft("f16_heavy_sluggish").stick_gain,
                   added_mass_kg=100.0)  # fmt: skip
    fam = replace(base, randomise=Randomisation(aileron=(2.0, 2.0), added_mass_kg=(50.0, 50.0)))
    v = draw_variant(fam, 3)
    assert v.stick_gain.aileron == pytest.approx(1.0)  # 0.5 x 2
    assert v.stick_gain.elevator == base.stick_gain.elevator  # no range: unchanged
    assert v.added_mass_kg == pytest.approx(150.0)
    plain = load_aircraft("f16")
    assert draw_variant(plain, 3) is plain  # no randomise: the config itself


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"aileron": [1.2, 0.8]}, "low <= high"),
        ({"elevator": [0.0, 1.0]}, r"gains in \(0, 10\]"),
        ({"rudder": [1.0]}, "a range"),
        ({"added_mass_kg": ["a", 3]}, "a range"),
    ],
)
def test_bad_ranges_are_named(bad, match):
    with pytest.raises(ValueError, match=match):
        Randomisation(**bad)


def test_an_unknown_randomise_key_is_refused(tmp_path):
    text = Path("configs/aircraft/f16_randomised.yaml").read_text()
    p = tmp_path / "bad.yaml"
    p.write_text(text.replace("  rudder: [0.8, 1.2]", "  flaps: [0.8, 1.2]"))
    with pytest.raises(ConfigError, match="flaps"):
        load_aircraft(p)


def test_the_frame_core_flies_each_episodes_variant():
    fam = load_aircraft("f16_randomised")
    cfg = BridgeConfig()
    ic, origin = initial_condition(cfg, None, None)
    core = FrameCore(cfg, fam, ic, origin, rejects=Rejects())
    v = core.vehicle
    seen = []
    for seed in (11, 12, 11):
        core.start_episode(seed)
        want = draw_variant(fam, seed)
        assert v.aircraft == want
        assert v.fdm["inertia/pointmass-weight-lbs[0]"] == pytest.approx(
            v._mass0_lbs + want.added_mass_kg / LB_KG
        )
        v._set_sticks((0.5, 0.0, 0.0))
        assert v.fdm["fcs/aileron-cmd-norm"] == pytest.approx(0.5 * want.stick_gain.aileron)
        for _ in range(20):  # 2 s of the same stick: the variant's roll response
            s = core.step()
        seen.append(s.roll_rad)
    assert seen[0] == seen[2] and seen[0] != seen[1]
    assert all(math.isfinite(x) for x in seen)


def test_the_bridge_process_names_the_variant_of_each_episode():
    proc, _port = start_bridge("--clock", "lockstep", "--aircraft", "f16_randomised", "--seed", "5")
    try:
        stop_bridge(proc)
        log = bridge_stderr(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
    want = draw_variant(load_aircraft("f16_randomised"), 5)
    m = re.search(r"episode seed 5 flies a variant of f16_randomised: gains aileron ([0-9.]+), "
                  r"elevator ([0-9.]+), rudder ([0-9.]+); added mass (-?[0-9]+) kg", log)  # fmt: skip
    assert m, log
    assert float(m.group(1)) == pytest.approx(want.stick_gain.aileron, abs=1e-3)
    assert float(m.group(4)) == pytest.approx(want.added_mass_kg, abs=1)
