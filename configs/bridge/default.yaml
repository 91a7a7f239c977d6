# Default bridge config: every key shown with its default value.
aircraft: f16
initial: {lat_deg: 59.0, lon_deg: 18.0, alt_m: 1524.0, airspeed_kcas: 500.0, heading_deg: 0.0}
initial_from_mission: true     # with --mission: start point and heading from the track
initial_jitter: {position_m: 0.0, alt_m: 0.0, heading_deg: 0.0, airspeed_kcas: 0.0, back_m: 0.0}  # seeded start perturbation (std devs)
envelope: {floor_m: 30.0, ceiling_m: 20000.0}
fdm_rate_hz: 120.0
control_period_s: 0.1          # one telemetry frame / stick sample (10 Hz)
rc_override_timeout_s: 3.0     # RC_OVERRIDE_TIME
gcs_sysid: 255                 # MAV_GCS_SYSID
reversed: {aileron: false, elevator: false, throttle: false, rudder: false}
throttle_from_rc: false        # keep the trimmed constant throttle
initial_mode: 0                # ArduPlane mode number at start (INITIAL_MODE); 0 = MANUAL
autopilot:                    # ArduPlane airspeed/throttle params served read-only; null: not served
  airspeed_cruise_m_s: null     # AIRSPEED_CRUISE
  airspeed_min_m_s: null        # AIRSPEED_MIN
  airspeed_max_m_s: null        # AIRSPEED_MAX
  trim_throttle_pct: null       # TRIM_THROTTLE
  thr_min_pct: null             # THR_MIN
  thr_max_pct: null             # THR_MAX
lockstep_timeout_s: 2.0
streams:
  ATTITUDE: 10.0
  GLOBAL_POSITION_INT: 10.0
  LOCAL_POSITION_NED: 10.0
  RC_CHANNELS: 10.0
  SERVO_OUTPUT_RAW: 1.0
  VFR_HUD: 4.0
  SYS_STATUS: 1.0
  SYSTEM_TIME: 1.0
realism:
  attitude_noise_rad: 0.0
  rate_noise_rad_s: 0.0
  position_noise_m: 0.0
  gps_rate_hz: 0.0
  gps_latency_s: 0.0
  telemetry_latency_s: 0.0
  wind_speed_m_s: 0.0
  wind_from_deg: 0.0
  turbulence_severity: 0
  turbulence_wind_20ft_m_s: 15.0
surface_disturbance:            # seeded pulses on the surfaces (DART demonstrations); off
  rate_hz: 0.0                  # pulse starts per simulated second (0 = off)
  duration_s: [0.5, 1.5]        # each pulse lasts U(lo, hi), s
  amplitude: [0.0, 0.0, 0.0]    # 1-sigma per axis (aileron, elevator, rudder), stick units
  start_after_s: 5.0            # none before this simulation time, s
signing_key_file: null
peer_timeout_s: 30.0
status_interval_s: 5.0
