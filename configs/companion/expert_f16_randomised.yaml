# The synthetic expert on the randomised F-16 (configs/aircraft/f16_randomised.yaml): the
# F-16's practice unchanged (configs/companion/expert_f16.yaml). The expert does not know
# which variant an episode flies; its feedback gains fly every one of them.
aircraft: f16_randomised
human:
  reaction_delay_s: [0.2, 0.3]
  hand_lag_s: 0.05
  tremor: [0.06, 0.03, 0.005]   # white: independent per frame (the clone cannot predict it)
  tremor_tau_s: 0.0
  lead_jitter: 0.15      # log-normal spread of the per-waypoint turn lead
max_bank_deg: 60.0
bank_bearing_deg: 10.0   # 20 gave a 3x-looser heading loop: the F-16 then misses left turns by ~280 m
k_bank: 1.0
k_roll_damp: 0.32   # anticipates the roll: the stick comes off as the rate builds
pull_per_g: 0.08
pitch_trim_deg: 0.0
pitch_per_elevation: 3.0
max_pitch_offset_deg: 5.0
k_pitch: 2.0
k_pitch_damp: 0.5
rudder_per_aileron: 0.0
turn_lead_m: 280.0  # aim moves from i to i+1 as exp(-distance / lead)
max_stick: 1.0
