# A small airframe as a real ArduPlane presents it (issue 21): the JSBSim Cessna 172P,
# the radio's throttle passed through in MANUAL (channel 3 flies the engine), and the
# airspeed/throttle parameters a companion fits its airspeed hold to
# (configs/companion: airspeed_hold.from_vehicle). The values are the C172's: cruise
# 100 KCAS ~ 51 m/s, stall ~ 25 m/s clean, Vno ~ 66 m/s.
aircraft: c172
throttle_from_rc: true
initial: {airspeed_kcas: 100.0}
autopilot:
  airspeed_cruise_m_s: 50.0
  airspeed_min_m_s: 30.0
  airspeed_max_m_s: 60.0
  trim_throttle_pct: 74.0
  thr_min_pct: 0.0
  thr_max_pct: 100.0
