"""Unit tests of the bridge's pure parts: stream schedule, stick slots, clock, realism, config."""

import math
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from common.config import load_config
from common.errors import ConfigError
from flightmath.geo import GeoOrigin
from sim_bridge.aircraft import load_aircraft
from sim_bridge.clock import ClockSpec, parse_clock
from sim_bridge.config import BridgeConfig, RealismConfig
from sim_bridge.counters import Rejects
from sim_bridge.inputs import StickInputs
from sim_bridge.realism import Realism
from sim_bridge.streams import StreamSchedule
from sim_bridge.vehicle import Vehicle

REPO = Path(__file__).resolve().parents[2]


def _count(sched, seconds, period=0.1):
    n = {}
    for k in range(int(round(seconds / period))):
        for name in sched.due(k * period):
            n[name] = n.get(name, 0) + 1
    return n


def test_schedule_default_rates_and_order():
    s = StreamSchedule(BridgeConfig().streams.as_dict())
    first = s.due(0.0)
    assert first[-1] == "ATTITUDE" and len(first) == 8
    s.reset_clock()
    n = _count(s, 10.0)
    assert n["ATTITUDE"] == 100 and n["LOCAL_POSITION_NED"] == 100
    assert n["VFR_HUD"] == 40 and n["SYS_STATUS"] == 10


def test_schedule_interval_semantics():
    s = StreamSchedule(BridgeConfig().streams.as_dict())
    assert s.set_interval_us(M.MAVLINK_MSG_ID_ATTITUDE, 250_000)
    assert s.set_interval_us(M.MAVLINK_MSG_ID_VFR_HUD, -1)
    assert s.set_interval_us(M.MAVLINK_MSG_ID_SYS_STATUS, 10_000)  # 100 Hz -> every frame
    assert not s.set_interval_us(M.MAVLINK_MSG_ID_HIL_STATE, 1000)
    n = _count(s, 10.0)
    assert n["ATTITUDE"] == 40 and "VFR_HUD" not in n and n["SYS_STATUS"] == 100
    assert s.set_interval_us(M.MAVLINK_MSG_ID_ATTITUDE, 0)
    assert s.interval_us(M.MAVLINK_MSG_ID_ATTITUDE) == 100_000
    assert s.request_data_stream(M.MAV_DATA_STREAM_ALL, 2, 1)
    s.reset_clock()
    assert _count(s, 10.0)["GLOBAL_POSITION_INT"] == 20


def _ov(src, target=1, **ch):
    m = M.MAVLink_rc_channels_override_message(
        target, 1, *[ch.get(f"ch{i}", 65535) for i in range(1, 9)]
    )
    m._header = M.MAVLink_header(70, srcSystem=src, srcComponent=190)
    return m


def test_stick_slots_follow_ardupilot_semantics():
    r = Rejects()
    inp = StickInputs(rejects=r, timeout_s=3.0, reversed_=(False, True, False, False))
    assert inp.on_rc_override(_ov(255, ch1=1750, ch2=1750, ch4=1250), 0.0)
    assert inp.sticks() == pytest.approx((0.5, -0.5, -0.5))  # ch2 reversed
    inp.on_rc_override(_ov(255, ch1=0), 1.0)  # release
    assert inp.sticks()[0] == 0.0 and inp.pwm[1] == 1750  # 65535 left ch2 alone
    assert not inp.on_rc_override(_ov(42, ch1=1900), 1.0)
    assert not inp.on_rc_override(_ov(255, target=3, ch1=1900), 1.0)
    inp.expire(3.1)  # ch2/ch4 were set at t = 0
    assert inp.sticks() == (0.0, 0.0, 0.0)
    inp.on_rc_override(_ov(255, ch1=9999), 4.0)
    assert inp.pwm[0] == 2000
    assert r.counts == {"override_not_gcs": 1, "override_wrong_target": 1, "pwm_out_of_range": 1}
    assert r.group_totals() == (0, 2, 1, 0)
    assert inp.channel_pwm(1350)[2] == 1350  # throttle slot shows the constant throttle


def test_clock_parsing():
    assert parse_clock("lockstep") == ClockSpec("lockstep")
    assert parse_clock("speedup:12.5") == ClockSpec("speedup", 12.5)
    assert str(parse_clock("speedup:4")) == "speedup:4"
    for bad in ("speedup:0", "speedup", "fast", "speedup:-2"):
        with pytest.raises(ConfigError):
            parse_clock(bad)


def _states(v, n):
    out = [v.state()]
    for _ in range(n):
        out.append(v.step([0.0, 0.0, 0.0], 0.1))
    return out


def test_realism_latency_gps_hold_and_seeded_noise():
    v = Vehicle(load_aircraft("f16"))
    truth = _states(v, 30)
    cfg = RealismConfig(gps_rate_hz=2.0, gps_latency_s=0.3, telemetry_latency_s=0.2)
    r = Realism(cfg, 0.1, GeoOrigin(59.0, 18.0))
    seen = [r.observe(s) for s in truth]
    # telemetry latency: frame k reports the attitude (and stamp) of frame k - 2
    assert seen[10].t_s == pytest.approx(truth[8].t_s)
    # GPS: fixes every 0.5 s, 0.3 s old, held in between
    north = [s.enu_m[1] for s in seen[10:20]]
    assert len(set(north)) <= 3
    assert seen[15].enu_m[1] < truth[13].enu_m[1]
    noisy = RealismConfig(attitude_noise_rad=0.01, position_noise_m=5.0)
    runs = []
    for seed in (1, 1, 2):
        rr = Realism(noisy, 0.1, GeoOrigin(59.0, 18.0))
        rr.rng = np.random.default_rng(seed)
        runs.append(np.array([[o.roll_rad, o.enu_m[0]] for o in map(rr.observe, truth)]))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    err = runs[0][:, 0] - np.array([s.roll_rad for s in truth])
    assert 0.005 < np.std(err) < 0.02


def test_wind_moves_the_aircraft_downwind():
    v = Vehicle(load_aircraft("f16"))
    r = Realism(RealismConfig(wind_speed_m_s=20.0, wind_from_deg=270.0), 0.1, GeoOrigin(59, 18))
    r.reset(0, v)
    for s in _states(v, 50)[1:]:
        # ground velocity = air-relative velocity (|.| = TAS) + wind (towards the east)
        air = s.vel_enu_m_s - np.array([20.0, 0.0, 0.0])
        assert np.linalg.norm(air) == pytest.approx(s.tas_m_s, rel=0.01)
    v.reset()  # the wind survives a reset
    assert v.fdm["atmosphere/wind-east-fps"] == pytest.approx(20.0 / 0.3048)


def test_default_config_file_matches_the_dataclass_defaults():
    cfg = load_config(BridgeConfig, REPO / "configs/bridge/default.yaml")
    assert cfg == BridgeConfig()
    load_config(BridgeConfig, REPO / "configs/bridge/realism.yaml")
    load_config(BridgeConfig, REPO / "configs/bridge/signing.yaml")


def test_config_errors_name_the_key(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("realism: {turbulence_severity: 9}\n")
    with pytest.raises(ConfigError, match="turbulence_severity"):
        load_config(BridgeConfig, p)
    p.write_text("rc_override_timeout_s: 0\n")
    with pytest.raises(ConfigError, match="rc_override_timeout_s"):
        load_config(BridgeConfig, p)
    p.write_text("streams: {ATTITUDE: -1}\n")
    with pytest.raises(ConfigError, match="ATTITUDE"):
        load_config(BridgeConfig, p)
    assert math.isclose(BridgeConfig().control_period_s * BridgeConfig().fdm_rate_hz, 12)
