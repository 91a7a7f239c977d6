"""The command line: help, usage errors (2), errors with a message (1)."""

import socket

from companion_proc import run_companion


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_help():
    r = run_companion("--help")
    assert r.returncode == 0
    for word in ("--connect", "--pilot", "--mission-from-vehicle", "--max-sim-s", "exit codes"):
        assert word in r.stdout


def test_usage_errors_exit_2():
    r = run_companion("--pilot", "neutral")  # neither --track nor --mission-from-vehicle
    assert r.returncode == 2 and "--track" in r.stderr
    r = run_companion("--track", "configs/tracks/task1.yaml", "--laps", "2", "--waypoints", "3")
    assert r.returncode == 2


def test_bad_pilot_and_bad_config_exit_1_with_a_message(tmp_path):
    r = run_companion("--pilot", "autopilot", "--track", "configs/tracks/task1.yaml")
    assert r.returncode == 1 and "unknown pilot 'autopilot'" in r.stderr
    cfg = tmp_path / "c.yaml"
    cfg.write_text("link: {heartbeat_wait: 3}\n")
    r = run_companion("--config", str(cfg), "--track", "configs/tracks/task1.yaml")
    assert r.returncode == 1 and "unknown key 'link.heartbeat_wait'" in r.stderr
    r = run_companion(
        "--pilot", f"bc:{tmp_path / 'missing.npz'}", "--track", "configs/tracks/task1.yaml"
    )
    assert r.returncode == 1 and "missing.npz" in r.stderr


def test_open_track_refuses_laps_before_connecting():
    r = run_companion("--track", "configs/tracks/task3.yaml", "--laps", "2")
    assert r.returncode == 1 and "is open: it is flown once" in r.stderr
    r = run_companion("--track", "configs/tracks/task1.yaml", "--waypoints", "0")
    assert r.returncode == 1 and "--waypoints must be >= 1" in r.stderr


def test_no_vehicle_heartbeat_timeout_exit_1(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("link: {heartbeat_wait_s: 1.0}\n")
    summary = tmp_path / "s.json"
    r = run_companion(
        "--connect", f"udp:127.0.0.1:{_free_udp_port()}", "--config", str(cfg),
        "--track", "configs/tracks/task1.yaml", "--summary", str(summary),
    )  # fmt: skip
    assert r.returncode == 1
    assert "no HEARTBEAT from vehicle system 1 within 1 s" in r.stderr
    assert '"exit_code": 1' in summary.read_text()
