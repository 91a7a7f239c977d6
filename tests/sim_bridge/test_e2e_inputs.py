"""Stick inputs over MAVLink: axes, 0/65535, timeout, GCS id, MANUAL_CONTROL, clamping."""

import math

import pytest
from bridge_fixture import running_bridge
from mavclient import IGNORE, Client
from pymavlink.dialects.v20 import ardupilotmega as M

pytestmark = pytest.mark.slow


@pytest.fixture()
def lockstep():
    with running_bridge("--clock", "lockstep") as (proc, port):
        yield port


def _reset(c):
    assert c.command(M.MAV_CMD_USER_1, -1).result == M.MAV_RESULT_ACCEPTED
    c.last_frame_ms = -1


@pytest.mark.parametrize(
    ("axis", "field"), [("ch1", "rollspeed"), ("ch2", "pitchspeed"), ("ch4", "yawspeed")]
)
def test_override_moves_the_aircraft_the_right_way(lockstep, axis, field):
    c = Client(lockstep)
    for pwm, sign in ((1700, 1.0), (1300, -1.0)):
        _reset(c)
        frames = c.fly(4, **{axis: pwm})
        rate = getattr(frames[-1]["ATTITUDE"], field)
        assert math.copysign(1.0, rate) == sign and abs(rate) > math.radians(0.2), (axis, pwm, rate)
        # RC_CHANNELS reports what was applied
        ch = int(axis[2:])
        assert getattr(frames[-1]["RC_CHANNELS"], f"chan{ch}_raw") == pwm
    c.close()


def test_release_and_ignore_semantics(lockstep):
    c = Client(lockstep)
    f = c.fly(2, ch1=1700)[-1]
    c.frame()
    c.override(ch1=IGNORE, ch2=IGNORE, ch4=IGNORE)  # 65535: leave as is
    f = c.frame()
    assert f["RC_CHANNELS"].chan1_raw == 1700
    c.override(ch1=0, ch2=IGNORE, ch4=IGNORE)  # 0: release to neutral
    f = c.frame()
    assert f["RC_CHANNELS"].chan1_raw == 1500
    c.close()


def test_override_times_out_in_simulation_time(lockstep):
    c = Client(lockstep)
    c.frame()
    c.override(ch1=1600)
    held = 0
    for _ in range(45):  # 4.5 s of frames, refreshing nothing
        f = c.frame()
        if f["RC_CHANNELS"].chan1_raw == 1600:
            held += 1
        c.override(ch1=IGNORE, ch2=IGNORE, ch4=IGNORE)
    assert 28 <= held <= 32  # RC_OVERRIDE_TIME = 3 s at 10 frames/s
    assert f["RC_CHANNELS"].chan1_raw == 1500
    c.close()


def test_only_the_gcs_sysid_is_obeyed(lockstep):
    gcs = Client(lockstep)
    other = Client(lockstep, sysid=42)
    gcs.fly(2)
    other.override(ch1=1900)
    other.override(ch1=1900, target=7)
    f = gcs.fly(2)[-1]
    assert f["RC_CHANNELS"].chan1_raw == 1500
    # MAV_GCS_SYSID can be changed like on ArduPilot
    gcs.mav.param_set_send(1, 1, b"MAV_GCS_SYSID", 42, M.MAV_PARAM_TYPE_INT32)
    gcs.wait("PARAM_VALUE", lambda m: m.param_id == "MAV_GCS_SYSID" and m.param_value == 42)
    other.drain()
    other.override(ch1=1900)
    f = other.frame()
    assert f["RC_CHANNELS"].chan1_raw == 1900
    st = gcs.request("SYS_STATUS")
    assert st.errors_count2 >= 2
    gcs.close()
    other.close()


def test_manual_control_joystick_path(lockstep):
    c = Client(lockstep)
    c.frame()
    roll = None
    for _ in range(8):
        c.mav.manual_control_send(1, 400, 600, 500, 32767, 0)  # x fwd, y right
        f = c.frame()
        roll = f["ATTITUDE"].rollspeed
    rc = f["RC_CHANNELS"]
    assert rc.chan1_raw == 1800 and rc.chan2_raw == 1300  # x forward = nose down
    assert rc.chan4_raw == 1500  # INT16_MAX released the yaw axis
    assert roll > math.radians(5)
    c.close()


def test_out_of_range_pwm_is_clamped_and_counted(lockstep):
    c = Client(lockstep)
    c.frame()
    c.override(ch1=2600, ch2=700)
    f = c.frame()
    assert f["RC_CHANNELS"].chan1_raw == 2000 and f["RC_CHANNELS"].chan2_raw == 1000
    st = c.request("SYS_STATUS")
    assert st.errors_count3 >= 2
    c.close()


def test_mavlink1_override_is_understood(lockstep):
    """The vehicle speaks MAVLink 2 and understands MAVLink 1."""
    import socket

    from pymavlink.dialects.v10 import ardupilotmega as M1

    c = Client(lockstep)
    c.frame()
    v1 = M1.MAVLink(None, srcSystem=255, srcComponent=190)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    frame = v1.rc_channels_override_encode(1, 1, 1650, 1500, 65535, 1500, 0, 0, 0, 0).pack(v1)
    assert frame[0] == 0xFE
    s.sendto(frame, ("127.0.0.1", lockstep))
    f = c.frame()
    assert f["RC_CHANNELS"].chan1_raw == 1650
    s.close()
    c.close()
