"""Signing accept/reject, fuzzing the port, and the CLI (help, bad config, signals, port file)."""

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from bridge_fixture import REPO, bridge_stderr, running_bridge, start_bridge, stop_bridge
from mavclient import Client
from pymavlink.dialects.v20 import ardupilotmega as M

pytestmark = pytest.mark.slow


def test_signing_rejects_unsigned_and_wrongly_signed(tmp_path):
    key = bytes(range(32))
    kf = tmp_path / "k.key"
    kf.write_text(key.hex())
    with running_bridge("--clock", "lockstep", "--signing-key", str(kf)) as (proc, port):
        good = Client(port, key=key)
        hb = good.heartbeat
        assert hb.get_signed()  # the vehicle signs what it sends
        bad = Client(port, compid=191)  # unsigned: its HEARTBEAT is still enough to get telemetry
        wrong = Client(port, compid=192, key=bytes(32), accept_any=True)
        good.frame()
        bad.override(ch1=1900)
        wrong.override(ch1=1100)
        time.sleep(0.3)
        good.drain()
        assert good.last_frame_ms == 0  # neither command advanced the lockstep frame
        good.override(ch1=1650)
        f = good.frame()
        assert f["RC_CHANNELS"].chan1_raw == 1650
        # unsigned parameter writes and commands are rejected too
        bad.mav.param_set_send(1, 1, b"RC_OVERRIDE_TIME", 9, M.MAV_PARAM_TYPE_REAL32)
        bad.mav.command_long_send(1, 1, M.MAV_CMD_USER_1, 0, 1, 0, 0, 0, 0, 0, 0)
        time.sleep(0.3)
        good.mav.param_request_read_send(1, 1, b"RC_OVERRIDE_TIME", -1)
        assert good.wait("PARAM_VALUE", lambda m: m.param_id == "RC_OVERRIDE_TIME").param_value == 3
        st = good.request("SYS_STATUS")
        assert st.errors_count1 >= 4
        for c in (good, bad, wrong):
            c.close()


def _mutations(rng, frames, n):
    out = []
    for _ in range(n):
        kind = rng.integers(5)
        if kind == 0:
            out.append(rng.bytes(int(rng.integers(1, 300))))
        else:
            f = bytearray(frames[int(rng.integers(len(frames)))])
            if kind == 1:  # flip bytes
                for _ in range(int(rng.integers(1, 4))):
                    f[int(rng.integers(len(f)))] ^= int(rng.integers(1, 256))
            elif kind == 2:  # truncate
                f = f[: int(rng.integers(1, len(f)))]
            elif kind == 3:  # glue garbage around it
                f = (
                    rng.bytes(int(rng.integers(0, 20)))
                    + bytes(f)
                    + rng.bytes(int(rng.integers(0, 20)))
                )
            else:  # unknown message id with a valid-looking header
                f[7], f[8], f[9] = 0xF0, 0xFF, 0x0F
            out.append(bytes(f))
    return out


def test_fuzz_then_valid_override_still_obeyed():
    rng = np.random.default_rng(11)
    enc = M.MAVLink(None, srcSystem=255, srcComponent=190)
    frames = [
        enc.rc_channels_override_encode(1, 1, 1900, 1100, 0, 1900, 0, 0, 0, 0).pack(enc),
        enc.manual_control_encode(1, 1000, -1000, 500, 1000, 0).pack(enc),
        enc.mission_count_encode(1, 1, 3).pack(enc),
        enc.mission_item_int_encode(1, 1, 5, 6, 16, 0, 1, 0, 0, 0, 0, 1, 2, 3).pack(enc),
        enc.param_set_encode(1, 1, b"RC_OVERRIDE_TIME", 1e9, 9).pack(enc),
        enc.command_long_encode(1, 1, 511, 0, 30, 1, 0, 0, 0, 0, 0).pack(enc),
        enc.heartbeat_encode(6, 8, 0, 0, 0).pack(enc),
    ]
    with running_bridge("--clock", "speedup:4") as (proc, port):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        junk = _mutations(rng, frames, 3000)
        for i, d in enumerate(junk):
            s.sendto(d, ("127.0.0.1", port))
            if i % 200 == 0:
                time.sleep(0.01)
        s.close()
        assert proc.poll() is None
        c = Client(port)
        c.collect(0.3)
        types = {m.get_type() for m in c.collect(1.0)}
        assert {"ATTITUDE", "GLOBAL_POSITION_INT", "HEARTBEAT"} <= types
        for _ in range(5):
            c.override(ch1=1700, ch2=1500, ch4=1500)
            time.sleep(0.05)
        rc = c.wait("RC_CHANNELS", lambda m: m.chan1_raw == 1700, timeout=3)
        assert rc.chan1_raw == 1700
        st = c.request("SYS_STATUS")
        assert st.errors_count1 > 100  # garbage was counted
        assert proc.poll() is None


def _cli(*args, timeout=60):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run(
        [sys.executable, "-m", "sim_bridge", *args],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout,
    )  # fmt: skip


def test_help_lists_the_documented_options():
    r = _cli("--help")
    assert r.returncode == 0
    for opt in (
        "--aircraft",
        "--listen",
        "--clock",
        "--mission",
        "--config",
        "--seed",
        "--out",
        "--port-file",
    ):
        assert opt in r.stdout


def test_bad_config_fails_at_start_naming_file_and_key(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("initial: {alt_m: 1524, spead: 3}\n")
    r = _cli("--config", str(cfg), "--listen", "127.0.0.1:0")
    assert r.returncode == 1
    assert str(cfg) in r.stderr and "initial.spead" in r.stderr
    cfg.write_text("fdm_rate_hz: 100\ncontrol_period_s: 0.015\n")
    r = _cli("--config", str(cfg), "--listen", "127.0.0.1:0")
    assert r.returncode == 1 and "whole number of FDM steps" in r.stderr
    r = _cli("--clock", "warp:9")
    assert r.returncode == 1 and "--clock" in r.stderr
    r = _cli("--aircraft", "sopwith")
    assert r.returncode == 1 and "unknown aircraft 'sopwith'" in r.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signals_exit_zero_and_log_the_address(sig):
    proc, port = start_bridge("--clock", "lockstep")
    time.sleep(0.3)
    proc.send_signal(sig)
    assert proc.wait(10) == 0
    assert f"listening on 127.0.0.1:{port} (clock lockstep)" in bridge_stderr(proc)
    stop_bridge(proc)


def test_gcs_failsafe_reports_critical_after_silence_as_arduplane(tmp_path):
    """FS_GCS_ENABL 1: silence from MAV_GCS_SYSID for FS_GCS_TIMEOUT turns HEARTBEAT to
    MAV_STATE_CRITICAL with a STATUSTEXT; the ground station's next heartbeat clears it.
    Off by default (ArduPlane's default), so silence alone changes nothing."""
    from bridge_fixture import running_bridge
    from mavclient import Client
    from pymavlink.dialects.v20 import ardupilotmega as M

    with running_bridge("--clock", "realtime") as (_, port):
        c = Client(port)  # sysid 255 = MAV_GCS_SYSID; its hello is a GCS heartbeat
        quiet = c.collect(3.0, types=["HEARTBEAT"])
        assert quiet and all(h.system_status == M.MAV_STATE_ACTIVE for h in quiet)
        c.mav.param_set_send(1, 1, b"FS_GCS_TIMEOUT", 2.0, M.MAV_PARAM_TYPE_REAL32)
        c.mav.param_set_send(1, 1, b"FS_GCS_ENABL", 1.0, M.MAV_PARAM_TYPE_INT32)
        c.hello()
        msgs = c.collect(4.5)
        hbs = [m.system_status for m in msgs if m.get_type() == "HEARTBEAT"]
        texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
        assert hbs[-1] == M.MAV_STATE_CRITICAL and M.MAV_STATE_ACTIVE in hbs, hbs
        assert "GCS failsafe on" in texts, texts
        c.hello()
        c.wait("HEARTBEAT", lambda h: h.system_status == M.MAV_STATE_ACTIVE, timeout=3)
        c.close()
