# The synthetic expert's "practice" on the JSBSim F-15 (companion.pilots.expert.ExpertConfig).
# Measured on the F-15 at 1524 m / 500 KCAS: aileron 0.1 -> ~7.5 deg/s roll rate
# (2.3x less than the F-16), elevator 0.1 -> ~1.5 g extra load factor.
# Practice = the F-16 gains rescaled by those ratios; the hand (delay, tremor) is the same.
aircraft: f15
human:
  reaction_delay_s: [0.2, 0.3]
  hand_lag_s: 0.05
  tremor: [0.06, 0.03, 0.005]
  tremor_tau_s: 0.0
  lead_jitter: 0.15
max_bank_deg: 60.0
bank_bearing_deg: 20.0
k_bank: 2.3
k_roll_damp: 0.70
pull_per_g: 0.067
pitch_trim_deg: 0.0
pitch_per_elevation: 3.0
max_pitch_offset_deg: 5.0
k_pitch: 1.7
k_pitch_damp: 0.42
rudder_per_aileron: 0.0
turn_lead_m: 250.0
max_stick: 1.0
