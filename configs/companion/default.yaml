# Default companion config (companion.config.CompanionConfig): every key with its default.
link:
  source_system: 255          # the GCS id the vehicle accepts RC overrides from
  source_component: 191       # MAV_COMP_ID_ONBOARD_COMPUTER
  vehicle_system: 1
  heartbeat_wait_s: 15.0      # first HEARTBEAT, else exit 1
  heartbeat_loss_s: 2.0       # then release channels 1-4 and exit 3
  stale_attitude_s: 0.5       # then stop commanding until ATTITUDE resumes
  gcs_heartbeat_period_s: 1.0
  rates_hz: {ATTITUDE: 10.0, LOCAL_POSITION_NED: 10.0, RC_CHANNELS: 10.0}
  rate_check_after_s: 3.0     # vehicle time
  rate_tolerance: 0.8
  command_ack_wait_s: 1.0
  mission_timeout_s: 15.0
  signing_key_file: null
throttle: null                # null: channel 3 = 65535 (vehicle keeps its trimmed throttle)
airspeed_hold:                # hold an airspeed with channel 3 instead (a real ArduPlane in MANUAL)
  target_m_s: null            # VFR_HUD airspeed to hold; null: off (or the vehicle's, below)
  from_vehicle: false         # true: target, trim and limits from the vehicle's AIRSPEED_*/TRIM_THROTTLE/THR_* params
  min_throttle: 0.0           # output limits, 0..1 (from_vehicle: THR_MIN/THR_MAX)
  max_throttle: 1.0
  trim: 0.6                   # throttle at zero error
  kp: 0.02                    # throttle per m/s
  ki: 0.004                   # throttle per m/s per s
estimator:
  position_sigma_m: 0.05      # raise to the GPS noise when the bridge's realism is on
  velocity_sigma_m_s: 0.05
  accel_sigma_m_s2: 30.0
progress_every_waypoints: 1
envelope:                     # envelope protection (docs/companion.md, "Envelope protection")
  protect: auto               # auto: on against a real-time vehicle, off in lockstep (evaluation); on | off
  max_bank_deg: 85.0
  max_pitch_deg: 45.0
  alt_band_m: 600.0           # from the track's mean waypoint altitude (the evaluation's band)
  recovery_mode: FBWA         # commanded at a protected breach, then the sticks are released; null: release only
handback:                     # when the companion commanded MANUAL (--set-manual) and stops
  mode: found                 # found: the mode it found; FBWA, RTL, ...: that mode; none: stay in MANUAL
  confirm_s: 3.0              # wait for a HEARTBEAT showing it
