"""Building the telemetry messages of one frame from a VehicleState (pymavlink classes).

Units follow the MAVLink message definitions: degE7, mm, cm/s, centidegrees
where the message says so; LOCAL_POSITION_NED is relative to home (track
origin at 0 m MSL), so -z is altitude MSL.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from flightmath.sticks import stick_to_pwm, throttle_to_pwm

from .vehicle import VehicleState

M = mavlink2
UINT16_MAX = 65535
# gyro, accel, mag, absolute pressure, differential pressure, GPS, RC receiver, AHRS:
# present, enabled and healthy.
_SENSORS = (
    M.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | M.MAV_SYS_STATUS_SENSOR_3D_MAG
    | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | M.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
    | M.MAV_SYS_STATUS_SENSOR_GPS
    | M.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
    | M.MAV_SYS_STATUS_AHRS
)
# ArduPilot (GCS_Common.cpp, update_sensor_status_flags) sets the GEOFENCE health bit
# whenever the fence has not failed, present or not; a vehicle without a fence therefore
# reports it healthy but neither present nor enabled. A ground station that sees it
# unhealthy reports a fence breach (MAVProxy does, on connect).
_HEALTH = _SENSORS | M.MAV_SYS_STATUS_GEOFENCE


def _hdg_deg(s: VehicleState) -> float:
    return math.degrees(s.yaw_rad) % 360.0


def attitude(s: VehicleState, ms: int):
    return M.MAVLink_attitude_message(
        ms, s.roll_rad, s.pitch_rad, s.yaw_rad, s.p_rad_s, s.q_rad_s, s.r_rad_s
    )


def global_position_int(s: VehicleState, ms: int):
    ve, vn, vu = s.vel_enu_m_s.tolist()  # Python floats: numpy scalars round 10x slower
    alt_mm = _i32(s.alt_m * 1000.0)
    return M.MAVLink_global_position_int_message(
        ms,
        _i32(s.lat_deg * 1e7),
        _i32(s.lon_deg * 1e7),
        alt_mm,
        alt_mm,  # home is at 0 m MSL
        _i16(vn * 100.0),
        _i16(ve * 100.0),
        _i16(-vu * 100.0),
        _i32(_hdg_deg(s) * 100.0) % 36000,
    )


def local_position_ned(s: VehicleState, ms: int):
    e, n, u = s.enu_m.tolist()
    ve, vn, vu = s.vel_enu_m_s.tolist()
    return M.MAVLink_local_position_ned_message(ms, n, e, -u, vn, ve, -vu)


def rc_channels(pwm16: list[int], ms: int):
    return M.MAVLink_rc_channels_message(ms, 16, *pwm16, UINT16_MAX, UINT16_MAX, 255)


def servo_output_raw(s: VehicleState, axis_pwm: tuple[int, int, int], ms: int):
    a, e, r = axis_pwm
    return M.MAVLink_servo_output_raw_message(
        (ms * 1000) & 0xFFFFFFFF, 0, a, e, throttle_to_pwm(s.throttle), r, 0, 0, 0, 0
    )


def servo_pwm(s: VehicleState) -> tuple[int, int, int]:
    return (stick_to_pwm(s.u[0]), stick_to_pwm(s.u[1]), stick_to_pwm(s.u[2]))


def vfr_hud(s: VehicleState):
    ve, vn, vu = s.vel_enu_m_s.tolist()
    return M.MAVLink_vfr_hud_message(
        s.airspeed_m_s,
        math.hypot(ve, vn),
        _i32(_hdg_deg(s)) % 360,
        _i32(s.throttle * 100.0),
        s.alt_m,
        vu,
    )


def sys_status(errors: tuple[int, int, int, int], total: int):
    c = [min(UINT16_MAX, e) for e in errors]
    return M.MAVLink_sys_status_message(
        _SENSORS, _SENSORS, _HEALTH, 0, UINT16_MAX, -1, -1, 0, min(UINT16_MAX, total), *c
    )


def system_time(unix_us: int, ms: int):
    return M.MAVLink_system_time_message(unix_us, ms)


def heartbeat(system_status: int, custom_mode: int = 0):
    """ArduPlane's HEARTBEAT: custom_mode is the mode number (0 MANUAL)."""
    base = (
        M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        | M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        | M.MAV_MODE_FLAG_SAFETY_ARMED
    )
    return M.MAVLink_heartbeat_message(
        M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_ARDUPILOTMEGA, base, custom_mode, system_status, 3
    )


def statustext(severity: int, text: str):
    return M.MAVLink_statustext_message(severity, text[:50].encode("ascii", "replace"), 0, 0)


def _i32(v: float) -> int:
    """Rounded and clamped to int32; 0 for a non-finite value (a NaN state after a
    numerical crash must still produce valid frames: the crash is reported, not fatal)."""
    if not math.isfinite(v):
        return 0
    i = int(round(v))
    return -2147483648 if i < -2147483648 else 2147483647 if i > 2147483647 else i


def _i16(v: float) -> int:
    if not math.isfinite(v):
        return 0
    i = int(round(v))
    return -32768 if i < -32768 else 32767 if i > 32767 else i
