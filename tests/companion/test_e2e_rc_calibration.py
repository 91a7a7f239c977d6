"""A vehicle with its own RC calibration (issue 9 item 3), end to end on loopback.

The bridge is given ArduPlane-style RCn_MIN/TRIM/MAX/REVERSED by PARAM_SET; the
companion reads them and maps its sticks through them; the bridge applies them to
the overrides as ArduPlane does; the dataset builder maps RC_CHANNELS back through
the values recorded in the tlog. So the labels equal the sticks the vehicle applied
(SERVO_OUTPUT_RAW), which with the default 1000-2000 mapping they would not.
"""

from __future__ import annotations

import numpy as np
import pytest
from bridge_fixture import running_bridge
from companion_proc import read_summary, run_companion
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as M

from common import mav as cmav
from flightmath.sticks import RcCalibration
from training.config import load_dataset_config
from training.dataset import build_dataset
from training.logread import read_vehicle_log

pytestmark = pytest.mark.slow

PARAMS = {
    "RC1_MIN": 1100, "RC1_TRIM": 1540, "RC1_MAX": 1900,
    "RC2_MIN": 1050, "RC2_TRIM": 1460, "RC2_MAX": 1950, "RC2_REVERSED": 1,
    "RC4_MIN": 1200, "RC4_TRIM": 1500, "RC4_MAX": 1800, "RC4_REVERSED": 1,
}  # fmt: skip


def _set_params(port: int) -> None:
    conn = cmav.connect(f"udpout:127.0.0.1:{port}", source_system=250)
    conn.mav.heartbeat_send(6, 8, 0, 0, 0)
    cmav.wait_heartbeat(conn, timeout_s=10)
    for name, value in PARAMS.items():
        for _ in range(20):
            conn.mav.param_set_send(1, 1, name.encode(), float(value), M.MAV_PARAM_TYPE_REAL32)
            m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
            if m is not None and m.param_id.rstrip("\x00") == name and m.param_value == value:
                break
        else:
            raise AssertionError(f"bridge did not take {name} = {value}")
    conn.close()


def test_sticks_map_through_the_vehicles_calibration_and_labels_map_back(tmp_path):
    tlog, summary = tmp_path / "cal.tlog", tmp_path / "cal.json"
    with running_bridge("--clock", "lockstep", "--mission", "configs/tracks/task1.yaml") as (
        _p,
        port,
    ):
        _set_params(port)
        r = run_companion(
            "--connect", f"udp:127.0.0.1:{port}", "--pilot", "expert", "--mission-from-vehicle",
            "--duration", "60", "--record", str(tlog), "--summary", str(summary),
        )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "RC1 (aileron): min 1100, trim 1540, max 1900 us" in r.stderr
    assert read_summary(summary)["frames"] > 500

    vlog = read_vehicle_log(tlog)
    cal = RcCalibration.from_params(vlog.params)
    assert cal.aileron.trim_us == 1540 and cal.elevator.reversed and cal.rudder.reversed

    applied, sent = {}, []
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    while (m := log.recv_match()) is not None:
        if m.get_type() == "SERVO_OUTPUT_RAW" and m.get_srcSystem() == 1:
            pwm = np.array([m.servo1_raw, m.servo2_raw, m.servo4_raw], float)
            applied[m.time_usec // 1000] = (pwm - 1500.0) / 500.0  # the bridge's surfaces
        elif m.get_type() == "RC_CHANNELS_OVERRIDE" and m.chan1_raw not in (0, 65535):
            sent.append((m.chan1_raw, m.chan2_raw, m.chan4_raw))
    # the companion's PWM stays inside the vehicle's calibrated range, and uses it
    sent = np.array(sent)
    assert sent[:, 0].min() >= 1100 and sent[:, 0].max() <= 1900
    assert sent[:, 2].min() >= 1200 and sent[:, 2].max() <= 1800

    cfg = load_dataset_config(None, {"resample": {"enabled": False}, "mirror": {"enabled": False}})
    cols, _ = build_dataset([tlog], cfg, progress=False)
    pairs = [
        (u, applied[int(round(t * 1000))])
        for u, t in zip(cols["u"], cols["label_t_s"], strict=True)
        if int(round(t * 1000)) in applied
    ]
    assert len(pairs) > 30  # SERVO_OUTPUT_RAW comes at 1 Hz
    labels, surfaces = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    # equal to PWM rounding (1 us over a 360-500 us half range, twice)
    np.testing.assert_allclose(labels, surfaces, atol=0.008)
    assert np.abs(surfaces).max() > 0.02  # the expert moved the sticks
    # the project's default 1000-2000 mapping of the same PWM would be far off: the check
    # above can fail
    pwm = np.array([cal.sticks_to_pwm(u) for u in labels], float)
    naive = (pwm - 1500.0) / 500.0
    assert np.abs(naive - surfaces).max() > 0.05
