# The synthetic expert's "practice" on the JSBSim F-16 (companion.pilots.expert.ExpertConfig).
# Measured on the F-16 at 1524 m / 500 KCAS: aileron 0.1 -> ~17 deg/s roll rate,
# elevator 0.1 -> ~1.3 g extra load factor (the FCS commands g).
aircraft: f16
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
rollout_lead_deg: 4.0
k_bank: 0.5
k_roll_damp: 0.05
k_alt: 0.1
max_vs_m_s: 20.0
k_vs: 0.5
max_vertical_accel_m_s2: 10.0
elevator_per_g: 0.08
k_trim: 0.0001
max_trim: 0.2
rudder_per_aileron: 0.0
turn_lead_s: 2.5
min_lead_s: 0.3
altitude_m: null
max_stick: 1.0
