"""Seeded initial-condition jitter (sim_bridge.jitter)."""

from __future__ import annotations

import numpy as np
import pytest

from flightmath.geo import GeoOrigin
from sim_bridge.jitter import InitialJitter, jitter_initial
from sim_bridge.vehicle import InitialCondition

ORIGIN = GeoOrigin(59.0, 18.0)
IC = InitialCondition(
    lat_deg=59.0, lon_deg=18.0, alt_m=1524.0, airspeed_kcas=500.0, heading_deg=0.0
)
J = InitialJitter(position_m=100.0, alt_m=15.0, heading_deg=2.0, airspeed_kcas=5.0)


def test_off_by_default_is_identity():
    assert jitter_initial(IC, InitialJitter(), 7, ORIGIN) is IC


def test_same_seed_same_start_other_seed_other_start():
    a, b, c = (jitter_initial(IC, J, s, ORIGIN) for s in (3, 3, 4))
    assert a == b
    assert a != c


def test_spread_matches_the_configured_std():
    starts = [jitter_initial(IC, J, s, ORIGIN) for s in range(400)]
    enu = np.array([ORIGIN.to_local(s.lat_deg, s.lon_deg, s.alt_m) for s in starts])
    hdg = np.array([(s.heading_deg + 180) % 360 - 180 for s in starts])
    assert enu[:, 0].std() == pytest.approx(100.0, rel=0.15)
    assert enu[:, 1].std() == pytest.approx(100.0, rel=0.15)
    assert enu[:, 2].std() == pytest.approx(15.0, rel=0.15)
    assert hdg.std() == pytest.approx(2.0, rel=0.15)
    assert np.mean([s.airspeed_kcas for s in starts]) == pytest.approx(500.0, abs=1.0)


def test_negative_std_is_rejected():
    with pytest.raises(ValueError, match="initial_jitter.alt_m"):
        InitialJitter(alt_m=-1.0)


def test_back_m_starts_farther_back_along_the_heading_and_keeps_the_other_draws():
    far = InitialJitter(
        position_m=100.0, alt_m=15.0, heading_deg=2.0, airspeed_kcas=5.0, back_m=20000.0
    )
    for s in range(50):
        a, b = jitter_initial(IC, J, s, ORIGIN), jitter_initial(IC, far, s, ORIGIN)
        assert (a.heading_deg, a.airspeed_kcas, a.alt_m) == (
            b.heading_deg,
            b.airspeed_kcas,
            b.alt_m,
        )
        ea, eb = (
            ORIGIN.to_local(a.lat_deg, a.lon_deg, a.alt_m),
            ORIGIN.to_local(b.lat_deg, b.lon_deg, b.alt_m),
        )
        d = eb - ea  # heading 0 (north): only south, by U(0, 20 km)
        assert abs(d[0]) < 1.0 and -20000.0 <= d[1] <= 0.0


def test_alt_limit_clips_only_the_altitude_offset():
    """bcpilot's demonstrations: sigma 300 m, clipped at 550 m, so no start lies outside
    the 600 m altitude band (unclipped, 2 of 30 flights of five dev sets ended at t = 0)."""
    wide = InitialJitter(position_m=2000.0, alt_m=300.0, heading_deg=25.0)
    clipped = InitialJitter(position_m=2000.0, alt_m=300.0, heading_deg=25.0, alt_limit_m=550.0)
    seen_clip = False
    for seed in range(200):
        a, b = jitter_initial(IC, wide, seed, ORIGIN), jitter_initial(IC, clipped, seed, ORIGIN)
        assert abs(b.alt_m - IC.alt_m) <= 550.0 + 1e-6
        assert (a.lat_deg, a.lon_deg, a.heading_deg) == (b.lat_deg, b.lon_deg, b.heading_deg)
        if abs(a.alt_m - IC.alt_m) > 550.0:
            seen_clip = True
        else:
            assert a.alt_m == b.alt_m
    assert seen_clip
