"""Lockstep: hold at frame 0, determinism, timeout; clock speed does not change the flight;
crash -> EMERGENCY -> reset."""

import time

import numpy as np
import pytest
from bridge_fixture import running_bridge
from mavclient import Client
from pymavlink.dialects.v20 import ardupilotmega as M

pytestmark = pytest.mark.slow
TRACK = "configs/tracks/task1.yaml"


def _flight(sticks, *extra):
    with running_bridge("--clock", "lockstep", "--mission", TRACK, *extra) as (proc, port):
        c = Client(port)
        rows = []
        for u in sticks:
            f = c.frame()
            a, p = f["ATTITUDE"], f.get("LOCAL_POSITION_NED")
            rows.append((a.time_boot_ms, a.roll, a.pitch, a.yaw, a.rollspeed, p.x, p.y, p.z))
            c.override(
                ch1=int(1500 + 500 * u[0]), ch2=int(1500 + 500 * u[1]), ch4=int(1500 + 500 * u[2])
            )
        c.close()
    return np.array(rows)


def test_two_lockstep_runs_are_identical():
    sticks = np.random.default_rng(7).uniform(-0.4, 0.4, size=(120, 3))
    a = _flight(sticks)
    b = _flight(sticks)
    np.testing.assert_array_equal(a, b)
    assert a[-1, 0] == 11900  # one frame of 0.1 s per command
    assert np.ptp(a[:, 1]) > 0.05  # the sticks did something


def test_realism_is_seeded():
    sticks = np.zeros((40, 3))
    cfg = "configs/bridge/realism.yaml"
    a = _flight(sticks, "--config", cfg, "--seed", "5")
    b = _flight(sticks, "--config", cfg, "--seed", "5")
    c = _flight(sticks, "--config", cfg, "--seed", "6")
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_holds_at_frame_zero_until_the_first_command():
    with running_bridge("--clock", "lockstep") as (proc, port):
        c = Client(port)
        assert c.heartbeat.system_status == M.MAV_STATE_STANDBY
        msgs = c.collect(0.8)
        att = [m for m in msgs if m.get_type() == "ATTITUDE"]
        assert len(att) >= 4 and {m.time_boot_ms for m in att} == {0}
        c.override()
        f = c.frame()
        f = c.frame() if f["ATTITUDE"].time_boot_ms == 0 else f
        assert f["ATTITUDE"].time_boot_ms == 100
        c.close()


def test_lockstep_timeout_continues_on_last_sticks(tmp_path):
    cfg = tmp_path / "b.yaml"
    cfg.write_text("lockstep_timeout_s: 0.2\n")
    with running_bridge("--clock", "lockstep", "--config", str(cfg)) as (proc, port):
        c = Client(port)
        c.frame()
        c.override(ch1=1600)
        t0 = time.monotonic()
        msgs = c.collect(1.5, types="ATTITUDE")
        stamps = sorted({m.time_boot_ms for m in msgs})
        assert 4 <= len(stamps) <= 9, stamps  # about one frame per 0.2 s of silence
        rc = c.request("RC_CHANNELS")
        assert rc.chan1_raw == 1600
        assert time.monotonic() - t0 < 5
        c.close()


def test_speedup_gives_the_same_flight_as_lockstep():
    """No stick input: the FDM steps the same fixed frames whatever the clock."""
    n = 30
    lock = _flight(np.zeros((n, 3)))
    with running_bridge("--clock", "speedup:10", "--mission", TRACK) as (proc, port):
        c = Client(port)
        rows = {}
        deadline = time.monotonic() + 15
        while len(rows) < n + 10 and time.monotonic() < deadline:
            f = c.frame()
            a, p = f["ATTITUDE"], f["LOCAL_POSITION_NED"]
            rows[a.time_boot_ms] = (
                a.time_boot_ms,
                a.roll,
                a.pitch,
                a.yaw,
                a.rollspeed,
                p.x,
                p.y,
                p.z,
            )
        c.close()
    common = [r for r in lock if int(r[0]) in rows]
    assert len(common) >= 15
    for r in common:
        np.testing.assert_allclose(r, rows[int(r[0])], rtol=0, atol=1e-5)


def test_crash_emergency_and_reset():
    with running_bridge("--clock", "lockstep", "--mission", TRACK) as (proc, port):
        c = Client(port)
        for _ in range(400):
            f = c.frame()
            if "STATUSTEXT" in f:
                break
            c.override(ch2=1000)  # full nose down
        c.override(ch2=1000)
        c.wait("HEARTBEAT", lambda m: m.system_status == M.MAV_STATE_EMERGENCY, timeout=5)
        crash_ms = c.wait("ATTITUDE").time_boot_ms
        # stepping has stopped: commands do not advance time
        c.override()
        time.sleep(0.3)
        c.drain()
        assert c.last_frame_ms == crash_ms
        ack = c.command(M.MAV_CMD_USER_1, 3)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        c.wait("HEARTBEAT", lambda m: m.system_status != M.MAV_STATE_EMERGENCY, timeout=5)
        gp = c.wait("GLOBAL_POSITION_INT", lambda m: m.time_boot_ms == 0)
        assert abs(gp.alt / 1000.0 - 1524.0) < 2.0
        c.mav.param_request_read_send(1, 1, b"SIM_SEED", -1)
        assert c.wait("PARAM_VALUE", lambda m: m.param_id == "SIM_SEED").param_value == 3
        c.last_frame_ms = -1
        f = c.frame()
        assert f["ATTITUDE"].time_boot_ms == 0
        c.override()
        assert c.frame()["ATTITUDE"].time_boot_ms == 100  # flying again
        c.close()
