"""sim_bridge.disturbance: seeded surface pulses (DART demonstrations); over MAVLink the
label (RC_CHANNELS) stays the pilot's input and SERVO_OUTPUT_RAW shows the surfaces."""

import numpy as np
import pytest
from bridge_fixture import running_bridge
from mavclient import Client

from sim_bridge.disturbance import SurfaceDisturbance, SurfaceDisturbanceConfig

CFG = SurfaceDisturbanceConfig(
    rate_hz=0.2, duration_s=(0.5, 1.5), amplitude=(0.3, 0.1, 0.0), start_after_s=1.0
)


def _series(cfg, seed, n=6000):
    d = SurfaceDisturbance(cfg, 0.1)
    d.reset(seed)
    return np.array([d.at(0.1 * k).copy() for k in range(n)]), d.pulses


def test_off_by_default_and_identity():
    d = SurfaceDisturbance(SurfaceDisturbanceConfig(), 0.1)
    assert not d.cfg.enabled
    assert d.apply((0.2, -0.1, 0.0), 50.0) == (0.2, -0.1, 0.0)


def test_pulses_are_seeded_piecewise_constant_and_at_the_rate():
    a, n = _series(CFG, 7)
    b, _ = _series(CFG, 7)
    c, _ = _series(CFG, 8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all(a[:10] == 0)  # none before start_after_s
    assert np.all(a[:, 2] == 0)  # zero amplitude on the rudder
    on = np.any(a != 0, axis=1)
    # 600 s at 0.2 pulses/s, ~1 s each plus the gaps: about 100 pulses, on ~15 % of frames
    assert 60 <= n <= 150 and 0.05 < on.mean() < 0.3
    starts = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    lengths = np.diff(np.flatnonzero(np.diff(on.astype(int)) != 0))
    assert len(starts) > 30 and lengths.min() >= 1
    assert 0.15 < np.std(a[on, 0]) < 0.45  # aileron amplitude ~0.3


def test_apply_clips_to_the_stick_range():
    d = SurfaceDisturbance(
        SurfaceDisturbanceConfig(rate_hz=100.0, amplitude=(1.0, 1.0, 1.0), start_after_s=0), 0.1
    )
    d.reset(1)
    for k in range(50):
        out = d.apply((0.9, -0.9, 0.5), 0.1 * k)
        assert all(-1.0 <= v <= 1.0 for v in out)


@pytest.mark.parametrize(
    "bad", [{"rate_hz": -1}, {"duration_s": (2.0, 1.0)}, {"amplitude": (0.1, 2.0, 0.0)}]
)
def test_bad_config_is_refused(bad):
    with pytest.raises(ValueError, match="surface_disturbance"):
        SurfaceDisturbanceConfig(**bad)


@pytest.mark.slow
def test_label_stays_the_pilot_input_surfaces_are_reported(tmp_path):
    cfg = tmp_path / "dart.yaml"
    cfg.write_text(
        "surface_disturbance: {rate_hz: 2.0, duration_s: [0.5, 1.0], amplitude: [0.3, 0.1, 0.0], start_after_s: 0.0}\n"
        "streams: {SERVO_OUTPUT_RAW: 10.0}\n"
    )
    with running_bridge("--clock", "lockstep", "--config", str(cfg), "--seed", "4") as (_p, port):
        c = Client(port)
        frames = c.fly(60, ch1=1550, ch2=1500, ch4=1500)
        c.close()
    later = frames[3:]
    assert all(f["RC_CHANNELS"].chan1_raw == 1550 for f in later)  # the pilot's stick
    servo = np.array([f["SERVO_OUTPUT_RAW"].servo1_raw for f in later if "SERVO_OUTPUT_RAW" in f])
    assert len(servo) > 40
    assert np.any(np.abs(servo - 1550) > 20)  # disturbed surfaces
    assert np.any(servo == 1550)  # and undisturbed frames between pulses
