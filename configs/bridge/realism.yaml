# Example: the paper's "future work" conditions -- sensor noise, a 5 Hz GPS
# with 0.2 s latency, 0.1 s telemetry latency, a 10 m/s westerly and light turbulence.
realism:
  attitude_noise_rad: 0.005
  rate_noise_rad_s: 0.002
  position_noise_m: 2.0
  gps_rate_hz: 5.0
  gps_latency_s: 0.2
  telemetry_latency_s: 0.1
  wind_speed_m_s: 10.0
  wind_from_deg: 270.0
  turbulence_severity: 2
  turbulence_wind_20ft_m_s: 10.0
