# The synthetic expert's "practice" on the heavy, sluggish F-16 (configs/aircraft/
# f16_heavy_sluggish.yaml: aileron x0.5 and elevator x0.7 per unit stick, 1500 kg more).
# The same pilot as configs/companion/expert_f16.yaml with its stick gains scaled by the
# inverse of the stick gains (aileron x2, elevator x1/0.7), as for the shaped F-16
# (expert_f16_shaped.yaml); the F-16's FCS commands roll rate and g, so the extra mass
# changes the response less than the gains do. Its hand (delay, lag, tremor in stick
# units) is unchanged.
aircraft: f16_heavy_sluggish
human:
  reaction_delay_s: [0.2, 0.3]
  hand_lag_s: 0.05
  tremor: [0.06, 0.03, 0.005]   # white: independent per frame (the clone cannot predict it)
  tremor_tau_s: 0.0
  lead_jitter: 0.15      # log-normal spread of the per-waypoint turn lead
max_bank_deg: 60.0
bank_bearing_deg: 10.0
k_bank: 2.0          # 1.0 / 0.5
k_roll_damp: 0.64    # 0.32 / 0.5
pull_per_g: 0.114    # 0.08 / 0.7
pitch_trim_deg: 0.0
pitch_per_elevation: 3.0
max_pitch_offset_deg: 5.0
k_pitch: 2.857       # 2.0 / 0.7
k_pitch_damp: 0.714  # 0.5 / 0.7
rudder_per_aileron: 0.0
turn_lead_m: 280.0
max_stick: 1.0
