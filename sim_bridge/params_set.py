"""The bridge's parameter set (names as in ArduPilot where ArduPilot has them).

| name              | meaning                                          | writable |
|-------------------|--------------------------------------------------|----------|
| SYSID_THISMAV     | vehicle system id (1)                            | no       |
| MAV_GCS_SYSID     | the only system whose stick inputs are obeyed    | yes      |
| RC_OVERRIDE_TIME  | override timeout, s (-1 = never)                 | yes      |
| RC1..RC4_REVERSED | channel reversal 0/1 (aileron, elevator, throttle, rudder) | yes |
| RC1..RC4_MIN, _TRIM, _MAX | RC input calibration, us (default 1000/1500/2000; ArduPlane's own default 1100/1500/1900): sticks are read through them as ArduPlane's MANUAL mode reads overrides | yes |
| SIM_RATE_HZ       | JSBSim step rate, Hz                             | no       |
| SIM_CTRL_PERIOD   | control frame period, s                          | no       |
| SIM_SPEEDUP       | clock speed (0 = lockstep)                       | no       |
| SIM_LOCKSTEP_TMO  | lockstep wait for the pilot, s                   | yes      |
| SIM_THR_RC        | obey throttle from RC channel 3 (0/1)            | yes      |
| SIM_SEED          | current episode seed                             | no       |
| SIM_FLOOR_M       | crash floor above ground, m                      | no       |
| SIM_WIND_SPD      | steady wind speed, m/s                           | yes      |
| SIM_WIND_DIR      | direction the wind blows from, deg               | yes      |
| FS_GCS_ENABL      | GCS failsafe on silence from MAV_GCS_SYSID (0/1) | yes      |
| FS_GCS_TIMEOUT    | that silence, s                                  | yes      |
| SIM_FAILSAFE      | force a failsafe: HEARTBEAT reports CRITICAL     | yes      |
| AIRSPEED_CRUISE, AIRSPEED_MIN, AIRSPEED_MAX, TRIM_THROTTLE, THR_MIN, THR_MAX | the airframe's airspeeds (m/s) and throttle (%), when the config's ``autopilot`` sets them | no |
"""

from __future__ import annotations

from .params import Param


def build_params(b) -> list[Param]:
    inp = b.inputs

    def set_rev(i: int):
        def f(v: float) -> None:
            r = list(inp.reversed)
            r[i] = bool(v)
            inp.reversed = tuple(r)

        return f

    def set_cal(n: int, key: str):
        def f(v: float) -> None:
            inp.set_calibration(
                n, **{key: float(v)}
            )  # ValueError: need min < max, trim in [min, max]

        return f

    def set_wind_spd(v: float) -> None:
        b.realism.wind_speed_m_s = v
        b.realism.apply_wind(b.vehicle)

    def set_wind_dir(v: float) -> None:
        b.realism.wind_from_deg = v
        b.realism.apply_wind(b.vehicle)

    def set_override_time(v: float) -> None:
        if not (v == -1 or 0 < v <= 120):
            raise ValueError("RC_OVERRIDE_TIME must be -1 (never) or in (0, 120] s")
        inp.timeout_s = v

    params = [
        Param("SYSID_THISMAV", lambda: 1.0, integer=True),
        Param("MAV_GCS_SYSID", lambda: inp.gcs_sysid, lambda v: setattr(inp, "gcs_sysid", int(v)), 1, 255, True),
        Param("RC_OVERRIDE_TIME", lambda: inp.timeout_s, set_override_time, -1, 120),
    ]  # fmt: skip
    for i in range(4):
        params.append(
            Param(f"RC{i + 1}_REVERSED", lambda i=i: float(inp.reversed[i]), set_rev(i), 0, 1, True)
        )
    for n in (1, 2, 3, 4):
        for key, attr in (("MIN", "min_us"), ("TRIM", "trim_us"), ("MAX", "max_us")):
            params.append(Param(f"RC{n}_{key}", lambda n=n, a=attr: getattr(inp.cal.channel(n), a),
                                set_cal(n, attr), 800, 2200, True))  # fmt: skip
    params += [
        Param("SIM_RATE_HZ", lambda: b.cfg.fdm_rate_hz),
        Param("SIM_CTRL_PERIOD", lambda: b.period_s),
        Param("SIM_SPEEDUP", lambda: 0.0 if b.lockstep else b.clock.speedup),
        Param("SIM_LOCKSTEP_TMO", lambda: b.lockstep_timeout_s, lambda v: setattr(b, "lockstep_timeout_s", v), 0.01, 600),
        Param("SIM_THR_RC", lambda: float(b.throttle_from_rc), lambda v: setattr(b, "throttle_from_rc", bool(v)), 0, 1, True),
        Param("SIM_SEED", lambda: float(b.seed), integer=True),
        Param("SIM_FLOOR_M", lambda: b.cfg.envelope.floor_m),
        Param("SIM_WIND_SPD", lambda: b.realism.wind_speed_m_s, set_wind_spd, 0, 100),
        Param("SIM_WIND_DIR", lambda: b.realism.wind_from_deg, set_wind_dir, 0, 360),
        Param("FS_GCS_ENABL", lambda: float(b.failsafe.enabled), lambda v: setattr(b.failsafe, "enabled", bool(v)), 0, 1, True),
        Param("FS_GCS_TIMEOUT", lambda: b.failsafe.timeout_s, lambda v: setattr(b.failsafe, "timeout_s", v), 2, 120),
        Param("SIM_FAILSAFE", lambda: float(b.failsafe.forced), lambda v: setattr(b.failsafe, "forced", bool(v)), 0, 1, True),
    ]  # fmt: skip
    for name, value in b.cfg.autopilot.served().items():  # read-only: describe the airframe
        params.append(Param(name, lambda v=value: v))
    return params
