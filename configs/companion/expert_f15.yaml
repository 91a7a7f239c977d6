# The synthetic expert's "practice" on the JSBSim F-15 (companion.pilots.expert.ExpertConfig).
# Measured on the F-15 at 1524 m / 500 KCAS: aileron 0.1 -> ~7.5 deg/s roll rate
# (2.3x less than the F-16), elevator 0.1 -> ~1.5 g extra load factor.
aircraft: f15
human:
  reaction_delay_s: [0.2, 0.3]
  hand_lag_s: 0.1
  tremor: [0.015, 0.008, 0.005]
  tremor_tau_s: 0.4
  lead_jitter: 0.15
  rollout_late_s: 0.6
  aim_error_m: 30.0
max_bank_deg: 60.0
k_course: 0.1
n_pronav: 3.0
rollout_lead_deg: 6.0     # rolls out 2.3x slower than the F-16: starts earlier
k_bank: 1.15
k_roll_damp: 0.12
k_alt: 0.1
max_vs_m_s: 20.0
k_vs: 0.5
max_vertical_accel_m_s2: 10.0
elevator_per_g: 0.067
k_trim: 0.00003   # slower trim than on the F-16: with fuel frozen at full the F-15 bleeds speed in turns and a faster trim winds up (departed on seed 1)
max_trim: 0.1
rudder_per_aileron: 0.0
turn_lead_s: 2.5
min_lead_s: 0.3
altitude_m: null
max_stick: 1.0
