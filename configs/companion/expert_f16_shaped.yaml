# The synthetic expert's "practice" on the shaped F-16 (configs/aircraft/f16_shaped.yaml):
# the same pilot as configs/companion/expert_f16.yaml with its stick gains scaled by the
# inverse of the stick shaping (aileron x2, elevator x4), so it flies the same turns with
# larger deliberate inputs; its hand (delay, lag, tremor in stick units) is unchanged.
# Plain F-16 notes:
# Measured on the F-16 at 1524 m / 500 KCAS: aileron 0.1 -> ~17 deg/s roll rate (the FCS
# commands roll rate), elevator 0.1 -> ~1.3 g extra load factor (the FCS commands g);
# level flight at about 0 deg pitch.
aircraft: f16_shaped
human:
  reaction_delay_s: [0.2, 0.3]
  hand_lag_s: 0.05
  tremor: [0.06, 0.03, 0.005]   # white: independent per frame (the clone cannot predict it)
  tremor_tau_s: 0.0
  lead_jitter: 0.15      # log-normal spread of the per-waypoint turn lead
max_bank_deg: 60.0
bank_bearing_deg: 10.0   # 20 gave a 3x-looser heading loop: the F-16 then misses left turns by ~280 m
k_bank: 2
k_roll_damp: 0.64   # anticipates the roll: the stick comes off as the rate builds
pull_per_g: 0.32
pitch_trim_deg: 0.0
pitch_per_elevation: 3.0
max_pitch_offset_deg: 5.0
k_pitch: 8
k_pitch_damp: 2
rudder_per_aileron: 0.0
turn_lead_m: 280.0  # aim moves from i to i+1 as exp(-distance / lead)
max_stick: 1.0
