"""A real ArduPlane's set-up, emulated by the bridge (issue 21), end to end on loopback.

- a stock throttle calibration (RC3_TRIM = RC3_MIN, as ArduPilot's plane.parm) flies,
  and channel 3 maps from RC3_MIN to RC3_MAX as ArduPlane reads it;
- a stick channel without a centre is refused with the channel named;
- a mode the companion commanded (--set-manual) is handed back after each exit path,
  except where the vehicle or someone else chose the mode;
- a TCP vehicle that vanishes is link loss at once: exit 3, one log line, no busy loop,
  and the summary says the release could not be sent.
"""

from __future__ import annotations

import contextlib
import select
import signal
import socket
import threading
import time

import pytest
from bridge_fixture import running_bridge
from companion_proc import read_summary, run_companion, start_companion
from pymavlink import mavutil

from common import mav as cmav

TASK1 = "configs/tracks/task1.yaml"
M = mavutil.mavlink
pytestmark = pytest.mark.slow


def _gcs(port: int):
    conn = cmav.connect(f"udpout:127.0.0.1:{port}", source_system=250)
    conn.mav.heartbeat_send(6, 8, 0, 0, 0)
    cmav.wait_heartbeat(conn, timeout_s=10)
    return conn


def _set_params(port: int, params: dict) -> None:
    conn = _gcs(port)
    for name, value in params.items():
        for _ in range(20):
            conn.mav.param_set_send(1, 1, name.encode(), float(value), M.MAV_PARAM_TYPE_REAL32)
            m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
            if m is not None and m.param_id.rstrip("\x00") == name and m.param_value == value:
                break
        else:
            raise AssertionError(f"bridge did not take {name} = {value}")
    conn.close()


def _mode(port: int) -> int:
    """The bridge's flight mode from a fresh HEARTBEAT."""
    conn = _gcs(port)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if m is not None and m.get_srcSystem() == 1:
            conn.close()
            return m.custom_mode
    raise AssertionError("no HEARTBEAT from the bridge")


def _set_mode(port: int, mode: int) -> None:
    conn = _gcs(port)
    conn.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0,
                               M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode, 0, 0, 0, 0, 0)  # fmt: skip
    conn.close()


def _wait_flying(comp, marker: str = "rate requests") -> list[str]:
    seen: list[str] = []
    while not any(marker in line for line in seen):
        line = comp.stderr.readline()
        assert line, "".join(seen)  # the companion ended before flying
        seen.append(line)
    time.sleep(1.0)
    return seen


def _read_tlog(path):
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    out = []
    while (m := log.recv_match()) is not None:
        out.append(m)
    return out


def test_a_stock_throttle_calibration_flies_and_channel_3_maps_min_to_max(tmp_path):
    bridge_cfg = tmp_path / "thr.yaml"
    bridge_cfg.write_text("throttle_from_rc: true\n")
    comp_cfg = tmp_path / "c.yaml"
    comp_cfg.write_text("throttle: 0.55\n")
    tlog, summary = tmp_path / "t.tlog", tmp_path / "t.json"
    with running_bridge("--clock", "lockstep", "--mission", TASK1, "--config", str(bridge_cfg)) as (
        _b,
        port,
    ):
        _set_params(port, {"RC3_MIN": 1100, "RC3_MAX": 1900, "RC3_TRIM": 1100})  # trim = min
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--track", TASK1,
            "--duration", "20", "--config", str(comp_cfg), "--record", str(tlog),
            "--summary", str(summary), timeout_s=120,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert "RC3 (throttle): min 1100, trim 1100, max 1900 us" in r.stderr
        _set_params(port, {"RC2_TRIM": 1000})  # the elevator now has no centre
        bad = run_companion("--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert",
                            "--track", TASK1, "--duration", "5", timeout_s=60)  # fmt: skip
    assert bad.returncode == 1
    assert "RC2 (elevator): trim 1000 us is at an end of 1000-2000 us" in bad.stderr, bad.stderr
    msgs = _read_tlog(tlog)
    sent = {m.chan3_raw for m in msgs if m.get_type() == "RC_CHANNELS_OVERRIDE"
            and m.chan1_raw not in (0, 65535)}  # fmt: skip
    assert sent == {1540}  # 1100 + 0.55 (1900 - 1100)
    # the vehicle reads it through RC3 as ArduPlane would: 55 % throttle, not 54 or 44
    thr = [m.throttle for m in msgs if m.get_type() == "VFR_HUD" and m.get_srcSystem() == 1]
    assert thr[-1] == 55


def test_a_commanded_mode_is_handed_back_after_each_exit_path(tmp_path):
    """The bridge starts in FBWA; the companion commands MANUAL (--set-manual) and, when
    it stops, hands FBWA back (or the configured mode) and says so in the summary."""
    fbwa = tmp_path / "fbwa.yaml"
    fbwa.write_text("initial_mode: 5\n")
    with running_bridge("--clock", "lockstep", "--mission", TASK1, "--config", str(fbwa)) as (
        _b,
        port,
    ):
        base = ("--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--track", TASK1,
                "--set-manual")  # fmt: skip

        def fly(*extra, name="s"):
            summary = tmp_path / f"{name}.json"
            r = run_companion(*base, *extra, "--summary", str(summary), timeout_s=90)
            return r, read_summary(summary)

        # exit 0, the goal reached
        r, s = fly("--duration", "5", name="ok")
        assert r.returncode == 0, r.stderr
        assert s["handback"] == {"found": "FBWA", "setting": "found", "mode": "FBWA",
                                 "sent": True, "confirmed": True, "why": None}  # fmt: skip
        assert "handed back: the vehicle is in FBWA again" in r.stderr
        assert _mode(port) == 5
        # exit 5, and a configured hand-back mode
        r, s = fly("--duration", "50", "--max-sim-s", "3", "--handback-mode", "rtl", name="max")
        assert r.returncode == 5 and s["handback"]["mode"] == "RTL" and s["handback"]["confirmed"]
        assert _mode(port) == 11
        _set_mode(port, 5)
        # exit 1: an unusable calibration found after MANUAL was commanded (the case)
        _set_params(port, {"RC1_TRIM": 1000})
        r, s = fly("--duration", "5", name="err")
        assert r.returncode == 1 and "RC1 (aileron)" in r.stderr, r.stderr
        assert s["handback"]["confirmed"] and _mode(port) == 5
        _set_params(port, {"RC1_TRIM": 1500})
        # exit 0 by SIGTERM mid-flight
        summary = tmp_path / "sig.json"
        comp = start_companion(*base, "--duration", "300", "--summary", str(summary))
        try:
            _wait_flying(comp)
            comp.send_signal(signal.SIGTERM)
            _, err = comp.communicate(timeout=60)
        finally:
            if comp.poll() is None:
                comp.kill()
                comp.wait()
        assert comp.returncode == 0, err
        assert read_summary(summary)["handback"]["confirmed"] and _mode(port) == 5
        # exit 6: someone else chose a mode mid-flight: theirs stands
        summary = tmp_path / "other.json"
        comp = start_companion(*base, "--duration", "300", "--summary", str(summary))
        try:
            _wait_flying(comp)
            _set_mode(port, 12)  # LOITER
            _, err = comp.communicate(timeout=60)
        finally:
            if comp.poll() is None:
                comp.kill()
                comp.wait()
        assert comp.returncode == 6, err
        s = read_summary(summary)
        assert not s["handback"]["sent"] and "someone else" in s["handback"]["why"]
        assert _mode(port) == 12
        _set_mode(port, 5)
        # exit 4: the vehicle's own failsafe: its mode stands, no command is sent
        summary = tmp_path / "fs.json"
        comp = start_companion(*base, "--duration", "300", "--summary", str(summary))
        try:
            _wait_flying(comp)
            gcs = _gcs(port)
            gcs.mav.param_set_send(1, 1, b"SIM_FAILSAFE", 1.0, M.MAV_PARAM_TYPE_INT32)
            _, err = comp.communicate(timeout=60)
        finally:
            if comp.poll() is None:
                comp.kill()
                comp.wait()
        assert comp.returncode == 4, err
        s = read_summary(summary)
        assert not s["handback"]["sent"] and "failsafe" in s["handback"]["why"]
        gcs.mav.param_set_send(1, 1, b"SIM_FAILSAFE", 0.0, M.MAV_PARAM_TYPE_INT32)
        gcs.close()
        # exit 7: envelope protection's own recovery mode is the hand-back
        protect = tmp_path / "protect.yaml"
        protect.write_text("envelope: {protect: on, max_bank_deg: 3.0}\n")  # unquoted on
        _set_mode(port, 12)
        r, s = fly("--duration", "300", "--config", str(protect), name="env")
        assert r.returncode == 7, r.stderr
        assert s["handback"]["found"] == "LOITER" and not s["handback"]["sent"]
        assert "recovery mode" in s["handback"]["why"] and _mode(port) == 5  # FBWA


class _TcpVehicle:
    """A TCP front for the bridge's UDP port, as SITL serves tcp:5760; ``vanish()``
    closes it the way a SITL that died does (EOF on the companion's socket)."""

    def __init__(self, udp_port: int) -> None:
        self.listen = socket.create_server(("127.0.0.1", 0))
        self.port = self.listen.getsockname()[1]
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.connect(("127.0.0.1", udp_port))
        self.conn: socket.socket | None = None
        self.gone = threading.Event()
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        self.conn, _ = self.listen.accept()
        while not self.gone.is_set():
            ready, _, _ = select.select([self.conn, self.udp], [], [], 0.05)
            with contextlib.suppress(OSError):
                if self.conn in ready and (data := self.conn.recv(65536)):
                    self.udp.send(data)
                if self.udp in ready:
                    self.conn.sendall(self.udp.recv(65536))

    def vanish(self) -> None:
        """The vehicle's end closes: FIN first (EOF at the companion), the socket later."""
        self.gone.set()
        time.sleep(0.05)
        self.conn.shutdown(socket.SHUT_WR)
        time.sleep(0.5)
        for s in (self.conn, self.listen, self.udp):
            if s is not None:
                s.close()


def test_a_tcp_vehicle_that_vanishes_is_link_loss_at_once(tmp_path):
    summary = tmp_path / "tcp.json"
    fbwa = tmp_path / "fbwa.yaml"
    fbwa.write_text("initial_mode: 5\n")
    with running_bridge("--clock", "lockstep", "--mission", TASK1, "--config", str(fbwa)) as (
        _b,
        port,
    ):
        vehicle = _TcpVehicle(port)
        comp = start_companion("--connect", f"tcp:127.0.0.1:{vehicle.port}", "--pilot",
                               "expert", "--track", TASK1, "--duration", "3000", "--set-manual",
                               "--summary", str(summary))  # fmt: skip
        try:
            seen = _wait_flying(comp, "companion INFO: flying")
            t_gone = time.monotonic()
            vehicle.vanish()
            out, err = comp.communicate(timeout=30)
            took_s = time.monotonic() - t_gone
        finally:
            if comp.poll() is None:
                comp.kill()
                comp.wait()
    err = "".join(seen) + err
    assert comp.returncode == 3, err
    assert took_s < 2.0  # at once, not after the 2 s heartbeat timeout
    assert "EOF on TCP socket" not in out + err  # pymavlink's busy-loop print
    assert err.count("closed the link tcp:127.0.0.1") == 1
    s = read_summary(summary)
    assert s["exit_reason"] == "link lost: end of stream (EOF)"
    assert s["frames"] > 10 and not s["channels_released"]
    assert s["release"] == {"sent": False, "why_not": "link closed (end of stream (EOF)): not sent"}
    # exit 3 after --set-manual: the hand-back cannot reach the vehicle, and says so
    assert not s["handback"]["sent"] and s["handback"]["why"].startswith("link closed")


def test_the_airspeed_hold_fits_itself_to_a_small_airframe(tmp_path):
    """A small airframe that passes the radio's throttle through and serves ArduPlane's
    airspeed parameters (configs/bridge/small_airframe.yaml, the JSBSim C172): the
    companion takes its target, trim and limits from them and drives channel 3."""
    comp_cfg = tmp_path / "hold.yaml"
    comp_cfg.write_text("airspeed_hold: {from_vehicle: true}\n")
    tlog = tmp_path / "small.tlog"
    with running_bridge("--clock", "lockstep", "--mission", TASK1,
                        "--config", "configs/bridge/small_airframe.yaml") as (_b, port):  # fmt: skip
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", "neutral", "--track", TASK1,
            "--duration", "40", "--config", str(comp_cfg), "--record", str(tlog), timeout_s=120,
        )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert ("airspeed hold fitted to the vehicle: target 50 m/s from AIRSPEED_CRUISE; "
            "trim 0.74, limits 0.00..1.00 from TRIM_THROTTLE, THR_MIN/MAX") in r.stderr  # fmt: skip
    pairs, speed = [], None  # (the last VFR_HUD airspeed, the next override's channel 3)
    for m in _read_tlog(tlog):
        if m.get_type() == "VFR_HUD" and m.get_srcSystem() == 1:
            speed = m.airspeed
        elif m.get_type() == "RC_CHANNELS_OVERRIDE" and m.chan1_raw not in (0, 65535):
            pairs.append((speed, m.chan3_raw))
    ch3 = [c for _, c in pairs]
    assert len(set(ch3)) > 5 and 1000 <= min(ch3) and max(ch3) <= 2000  # the hold moves it
    # trim 0.74 -> 1740 us through RC3 1000-2000; faster than the cruise: less than trim
    fast = [c for v, c in pairs if v is not None and v > 51.0]
    assert fast and max(fast) < 1740
