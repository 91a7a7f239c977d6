"""End to end on loopback: the real bridge process and the real companion process."""

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from bridge_fixture import running_bridge
from companion_proc import REPO, read_summary, run_companion, start_companion
from pymavlink import mavutil

from common import mav as cmav
from common.policy_file import save_policy_file
from common.trackfile import load_track
from flightmath.features import feature_spec
from flightmath.mission import track_from_mission
from flightmath.pipeline import StatePipeline

TASK1 = "configs/tracks/task1.yaml"
pytestmark = pytest.mark.slow


def _read_tlog(path):
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    out = []
    while (m := log.recv_match()) is not None:
        out.append(m)
    return out


def test_expert_one_lap_of_task1_in_lockstep(tmp_path):
    """Every passing distance under 150 m; the tlog opens in mavlogdump.py and rebuilds
    the same waypoint passes through the same StatePipeline."""
    tlog, summary = tmp_path / "lap.tlog", tmp_path / "lap.json"
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_proc, port):
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--mission-from-vehicle",
            "--laps", "1", "--record", str(tlog), "--summary", str(summary), "--seed", "1",
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        # The mission as downloaded gives the track file's waypoints.
        conn = cmav.connect(f"udpout:127.0.0.1:{port}")
        conn.mav.heartbeat_send(6, 8, 0, 0, 0)
        cmav.wait_heartbeat(conn, timeout_s=10)
        # in the companion's frame: the EKF origin (the bridge's is the track file's origin)
        from_file, file_origin = load_track(TASK1)
        downloaded, _ = track_from_mission(
            cmav.items_to_mission(cmav.download_mission(conn)), frame_origin=file_origin
        )
        conn.close()
    np.testing.assert_allclose(downloaded.waypoints_enu, from_file.waypoints_enu, atol=0.05)
    assert downloaded.closed and abs(downloaded.leg_m - from_file.leg_m) < 0.05

    s = read_summary(summary)
    assert s["exit_code"] == 0 and s["waypoints_passed"] == 5 and s["laps_completed"] == 1
    dists = [p["min_distance_m"] for p in s["passes"]]
    assert all(d < 150.0 for d in dists), dists
    assert s["actions"]["replaced"] == 0 and s["channels_released"]
    assert s["commands_sent"] >= s["frames"] > 2500
    assert "waypoint 5/5" in r.stderr and r.stdout.startswith("companion: exit 0")

    dump = subprocess.run(
        [sys.executable, str(Path(sys.executable).parent / "mavlogdump.py"), "--types",
         "ATTITUDE,RC_CHANNELS_OVERRIDE", str(tlog)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert dump.returncode == 0
    assert dump.stdout.count("ATTITUDE {") >= s["frames"]
    assert dump.stdout.count("RC_CHANNELS_OVERRIDE {") == s["commands_sent"] + 1  # + release

    # Rebuild from the log, as the dataset builder does (with the track the companion
    # flew, i.e. the downloaded one): identical passes.
    pipe, passes = StatePipeline(downloaded), []
    for m in _read_tlog(tlog):
        if m.get_srcSystem() != 1:
            continue
        if m.get_type() == "LOCAL_POSITION_NED":
            pipe.on_local_position_ned(m.time_boot_ms, m.x, m.y, m.z, m.vx, m.vy, m.vz)
        elif m.get_type() == "ATTITUDE":
            f = pipe.on_attitude_ms(
                m.time_boot_ms, m.roll, m.pitch, m.yaw, m.rollspeed, m.pitchspeed, m.yawspeed
            )
            if f is not None and f.passed is not None:
                passes.append(round(f.passed.min_distance_m, 3))
    assert passes == dists
    # d is in the tlog for the dataset builder: a mission cannot carry it
    from training.logread import read_vehicle_log

    assert read_vehicle_log(tlog).leg_m == pytest.approx(15000.0, abs=0.05)


@pytest.mark.parametrize(
    "aircraft,track",
    [("f15", "configs/tracks/task1.yaml"), ("f16", "configs/tracks/task2.yaml"),
     ("f16", "configs/tracks/task3.yaml")],
)  # fmt: skip
def test_expert_flies_the_other_tasks_and_the_second_aircraft(tmp_path, aircraft, track):
    summary = tmp_path / "o.json"
    with running_bridge("--clock", "lockstep", "--aircraft", aircraft, "--mission", track) as (
        _proc,
        port,
    ):
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--aircraft", aircraft,
            "--track", track, "--summary", str(summary),
        )  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = read_summary(summary)
    n = load_track(track)[0].n_waypoints
    assert s["waypoints_passed"] == n
    assert all(p["min_distance_m"] < 150.0 for p in s["passes"]), s["passes"]


def test_same_flags_fly_in_speedup(tmp_path):
    """No flag changes between clock modes: the companion reacts to frames, not wall time.

    A speedup bridge flies on its own from its first frame (at 20x, a few seconds of a
    loaded machine are a minute of flight with centred sticks), so the companion starts
    first and waits for the vehicle, as it would for a vehicle not yet powered. Envelope
    protection is on against any vehicle that is not lockstep, and would take over at
    the first frame of a bridge that flew on its own: it is turned off here."""
    summary = tmp_path / "x.json"
    cfg = tmp_path / "noprotect.yaml"
    cfg.write_text("envelope: {protect: 'off'}\nlink: {heartbeat_wait_s: 120}\n")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    comp = start_companion(
        "--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--track", TASK1,
        "--duration", "30", "--summary", str(summary), "--config", str(cfg),
    )  # fmt: skip
    try:
        _wait_for_stream(comp.stderr, "connection udp:")
        with running_bridge("--clock", "speedup:20", "--mission", TASK1,
                            "--listen", f"127.0.0.1:{port}"):  # fmt: skip
            _out, err = comp.communicate(timeout=120)
    finally:
        if comp.poll() is None:
            comp.kill()
            comp.wait()
    assert comp.returncode == 0, err
    s = read_summary(summary)
    assert 290 <= s["frames"] <= 310 and s["stale_events"] == 0


def _wait_for_stream(stream, text: str, timeout_s: float = 60.0) -> None:
    """Read a process's text stream until a line contains ``text``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = stream.readline()
        if not line:
            raise AssertionError(f"stream ended before {text!r}")
        if text in line:
            return
    raise AssertionError(f"no {text!r} within {timeout_s} s")


def test_neutral_keeps_the_link_alive_in_realtime(tmp_path):
    summary = tmp_path / "n.json"
    with running_bridge("--clock", "realtime", "--mission", TASK1) as (_proc, port):
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", "neutral", "--track", TASK1,
            "--duration", "4", "--summary", str(summary), timeout_s=60,
        )  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = read_summary(summary)
    assert 35 <= s["frames"] <= 45 and s["commands_sent"] >= s["frames"]
    assert s["stale_events"] == 0 and s["rate_warnings"] == []
    assert s["rates_hz"]["ATTITUDE"] == pytest.approx(10.0, rel=0.1)
    assert s["waypoints_passed"] == 0 and s["exit_reason"] == "flew 4.0 s"


def _wait_for(path: Path, text: str, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text():
            return
        time.sleep(0.05)
    raise AssertionError(f"{text!r} not in {path}:\n{path.read_text() if path.exists() else ''}")


def _start_logged(tmp_path, *args):
    err = tmp_path / "companion.err"
    fh = open(err, "w")  # noqa: SIM115 - closed by the caller through proc.wait
    proc = subprocess.Popen(
        [sys.executable, "-m", "companion", *args],
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.DEVNULL,
        stderr=fh,
    )
    return proc, err


def test_stale_telemetry_then_heartbeat_loss(tmp_path):
    """Freeze the bridge: 0.5 s -> stale (stop commanding, say so), resume -> command
    again; freeze for good -> after 2 s release channels 1-4 and exit 3."""
    summary, tlog = tmp_path / "h.json", tmp_path / "h.tlog"
    with running_bridge("--clock", "realtime", "--mission", TASK1) as (bridge, port):
        proc, err = _start_logged(
            tmp_path, "--connect", f"udp:127.0.0.1:{port}", "--pilot", "neutral", "--track", TASK1,
            "--duration", "600", "--summary", str(summary), "--record", str(tlog),
        )  # fmt: skip
        try:
            _wait_for(err, "flying neutral")
            time.sleep(1.0)
            os.kill(bridge.pid, signal.SIGSTOP)
            time.sleep(1.2)
            os.kill(bridge.pid, signal.SIGCONT)
            _wait_for(err, "ATTITUDE resumed")
            time.sleep(0.5)
            os.kill(bridge.pid, signal.SIGSTOP)
            t0 = time.monotonic()
            rc = proc.wait(timeout=20)
            waited = time.monotonic() - t0
        finally:
            os.kill(bridge.pid, signal.SIGCONT)
            if proc.poll() is None:
                proc.kill()
    text = err.read_text()
    assert rc == 3, text
    assert 0.9 < waited < 6.0  # 2 s after the last heartbeat (they come at 1 Hz)
    assert re.search(r"HEARTBEAT lost for 2\.\d s", text), text
    assert "telemetry is stale, stopped commanding" in text and "HEARTBEAT lost" in text
    s = read_summary(summary)
    assert s["exit_code"] == 3 and s["stale_events"] == 2 and s["channels_released"]
    overrides = [m for m in _read_tlog(tlog) if m.get_type() == "RC_CHANNELS_OVERRIDE"]
    last = overrides[-1]
    assert (last.chan1_raw, last.chan2_raw, last.chan3_raw, last.chan4_raw) == (0, 0, 0, 0)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_releases_channels_once_and_exits_0(tmp_path, sig):
    summary, tlog = tmp_path / "s.json", tmp_path / "s.tlog"
    with running_bridge("--clock", "realtime", "--mission", TASK1) as (_bridge, port):
        proc, err = _start_logged(
            tmp_path, "--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--track", TASK1,
            "--duration", "600", "--summary", str(summary), "--record", str(tlog),
        )  # fmt: skip
        _wait_for(err, "flying expert")
        time.sleep(1.0)
        proc.send_signal(sig)
        rc = proc.wait(timeout=20)
    assert rc == 0, err.read_text()
    s = read_summary(summary)
    assert s["exit_reason"] == f"stopped by {sig.name}" and s["channels_released"]
    overrides = [m for m in _read_tlog(tlog) if m.get_type() == "RC_CHANNELS_OVERRIDE"]
    releases = [m for m in overrides if (m.chan1_raw, m.chan2_raw, m.chan4_raw) == (0, 0, 0)]
    assert len(releases) == 1 and overrides[-1] is releases[0]
    assert len(overrides) >= 5


def _diving_policy(tmp_path):
    zero = [np.zeros((20, 12)), np.zeros((3, 20))]
    save_policy_file(
        tmp_path / "dive.npz",
        weights=zero,
        biases=[np.zeros(20), np.array([0.0, -1.0, 0.0])],
        activation="tanh",
        output="clip",
        input_mean=np.zeros(12),
        input_std=np.ones(12),
        meta={"feature_spec": feature_spec()},
    )
    return tmp_path / "dive.npz"


def test_diving_bc_policy_ends_in_emergency_exit_4(tmp_path):
    """A policy file that pushes the stick fully forward: the vehicle crashes, says
    EMERGENCY, and the companion exits 4 after releasing the channels. In lockstep the
    envelope protection is off by default (the evaluation), but the breaches are counted."""
    summary = tmp_path / "d.json"
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_bridge, port):
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", f"bc:{_diving_policy(tmp_path)}",
            "--track", TASK1, "--duration", "300", "--summary", str(summary), timeout_s=120,
        )  # fmt: skip
    assert r.returncode == 4, r.stderr
    assert "EMERGENCY" in r.stderr
    s = read_summary(summary)
    assert s["exit_code"] == 4 and s["channels_released"] and s["sim_s"] < 120
    env = s["envelope"]
    assert env["protect"] is False and env["events"]["pitch"] >= 1
    assert env["first"]["kind"] == "pitch"
    assert "protection off: counted only" in r.stderr


def test_envelope_protection_commands_fbwa_releases_and_exits_7(tmp_path):
    """With envelope.protect on, the first breach commands the recovery mode (FBWA), the
    sticks are released and the companion exits 7; the bridge reports FBWA."""
    cfg = tmp_path / "protect.yaml"
    cfg.write_text("envelope: {protect: 'on', max_pitch_deg: 20.0}\n")
    summary, tlog = tmp_path / "p.json", tmp_path / "p.tlog"
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_bridge, port):
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", f"bc:{_diving_policy(tmp_path)}",
            "--track", TASK1, "--duration", "300", "--summary", str(summary),
            "--config", str(cfg), "--record", str(tlog), timeout_s=120,
        )  # fmt: skip
        conn = cmav.connect(f"udpout:127.0.0.1:{port}", source_system=250)
        conn.mav.heartbeat_send(6, 8, 0, 0, 0)
        hb = cmav.wait_heartbeat(conn, timeout_s=10)
        conn.close()
    assert r.returncode == 7, r.stderr
    s = read_summary(summary)
    assert s["exit_reason"].startswith("envelope protection: pitch")
    assert s["envelope"]["protect"] is True and s["envelope"]["events"]["pitch"] == 1
    assert s["channels_released"]
    assert hb.custom_mode == 5  # FBWA
    sent = [m for m in _read_tlog(tlog) if m.get_type() == "COMMAND_LONG"
            and m.command == cmav.mav.MAV_CMD_DO_SET_MODE]  # fmt: skip
    assert len(sent) == 1 and sent[0].param2 == 5


def test_max_sim_s_exit_5(tmp_path):
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_bridge, port):
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", "neutral", "--track", TASK1,
            "--laps", "1", "--max-sim-s", "3", timeout_s=60,
        )  # fmt: skip
    assert r.returncode == 5, r.stderr
    assert "--max-sim-s 3 reached" in r.stdout


def test_vehicle_failsafe_critical_ends_in_exit_4_with_sticks_released(tmp_path):
    """ArduPlane reports MAV_STATE_CRITICAL while a failsafe is triggered; the companion
    stops commanding, releases the channels and exits 4 ("vehicle failsafe")."""

    summary = tmp_path / "f.json"
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_bridge, port):
        comp = start_companion("--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert",
                               "--track", TASK1, "--duration", "300", "--summary", str(summary))  # fmt: skip
        try:
            seen = []
            while not any("rate requests" in line for line in seen):  # about to fly
                line = comp.stderr.readline()
                assert line, "".join(seen)
                seen.append(line)
            time.sleep(1.0)
            gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255,
                                             source_component=190, dialect="ardupilotmega")  # fmt: skip
            gcs.mav.param_set_send(1, 1, b"SIM_FAILSAFE", 1.0,
                                   mavutil.mavlink.MAV_PARAM_TYPE_INT32)  # fmt: skip
            _, err = comp.communicate(timeout=60)
        finally:
            if comp.poll() is None:
                comp.kill()
                comp.wait()
    assert comp.returncode == 4, err
    assert "CRITICAL" in err
    s = read_summary(summary)
    assert s["exit_code"] == 4 and s["exit_reason"] == "vehicle failsafe" and s["channels_released"]
    assert s["frames"] >= 1  # it had been commanding


def test_airspeed_hold_drives_channel_3_towards_the_target(tmp_path):
    """A vehicle that passes the radio's throttle through (ArduPlane in MANUAL; the bridge
    with throttle_from_rc): the companion's airspeed hold moves channel 3 and the airspeed
    towards the target."""
    bridge_cfg = tmp_path / "thr.yaml"
    bridge_cfg.write_text("throttle_from_rc: true\n")
    comp_cfg = tmp_path / "hold.yaml"
    comp_cfg.write_text("airspeed_hold: {target_m_s: 200.0}\n")
    tlog = tmp_path / "hold.tlog"
    with running_bridge("--clock", "lockstep", "--mission", TASK1, "--config", str(bridge_cfg)) as (
        _b,
        port,
    ):
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--track", TASK1,
            "--duration", "90", "--config", str(comp_cfg), "--record", str(tlog), timeout_s=180,
        )  # fmt: skip
    assert r.returncode == 0, r.stderr
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    speeds, ch3 = [], []
    while (m := log.recv_match(type=["VFR_HUD", "RC_CHANNELS"])) is not None:
        if m.get_srcSystem() != 1:
            continue
        if m.get_type() == "VFR_HUD":
            speeds.append(m.airspeed)
        else:
            ch3.append(m.chan3_raw)
    assert len(set(ch3)) > 5  # the hold moves the throttle, not a constant
    assert min(ch3[len(ch3) // 2 :]) < 1500  # too fast: less throttle
    assert abs(speeds[-1] - 200.0) < abs(speeds[0] - 200.0) - 5.0


def test_flight_mode_is_checked_before_and_while_commanding(tmp_path):
    """A vehicle in AUTO: refused with a message naming the mode; --set-manual commands
    MANUAL and flies; a switch away from MANUAL mid-flight releases the sticks, exit 6."""
    from companion_proc import start_companion

    auto = tmp_path / "auto.yaml"
    auto.write_text("initial_mode: 10\n")  # ArduPlane AUTO
    with running_bridge("--clock", "lockstep", "--mission", TASK1, "--config", str(auto)) as (
        _b,
        port,
    ):
        base = ("--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--track", TASK1)
        r = run_companion(*base, "--duration", "5", timeout_s=60)
        assert r.returncode == 1 and "mode 10 (AUTO), not MANUAL" in r.stderr, r.stderr
        r = run_companion(*base, "--duration", "5", "--set-manual", timeout_s=60)
        assert r.returncode == 0, r.stderr
        assert "handed back: the vehicle is in AUTO again" in r.stderr  # issue 21
        summary = tmp_path / "m.json"
        comp = start_companion(*base, "--duration", "300", "--summary", str(summary),
                               "--set-manual")  # fmt: skip
        try:
            seen = []
            while not any("rate requests" in line for line in seen):  # past the mode check
                line = comp.stderr.readline()
                assert line, "".join(seen)  # the companion ended before flying
                seen.append(line)
            time.sleep(1.0)
            gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=250,
                                             dialect="ardupilotmega")  # fmt: skip
            gcs.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0,
                                      mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 5,
                                      0, 0, 0, 0, 0)  # fmt: skip
            _, err = comp.communicate(timeout=60)
        finally:
            if comp.poll() is None:
                comp.kill()
                comp.wait()
    assert comp.returncode == 6, "".join(seen) + err
    s = read_summary(summary)
    assert s["exit_reason"] == "vehicle left MANUAL (mode 5)" and s["channels_released"]
