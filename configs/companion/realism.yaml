# Companion config to pair with the bridge's configs/bridge/realism.yaml (noisy 5 Hz GPS
# reported 0.2 s late): the Kalman filter trusts the fixes less, knows their latency and
# ignores the re-reported (held) fixes. Everything else as in default.yaml.
estimator:
  position_sigma_m: 2.0
  velocity_sigma_m_s: 0.3
  accel_sigma_m_s2: 30.0
  measurement_delay_s: 0.2
  skip_repeated: true
