# ABLATION (issue 19): preprocess_delay025i.yaml at 0.27 s: the expert's average delay with its hand
# (0.2 or 0.3 s, half each, plus about 0.016 s for its 0.05 s hand lag at 10 Hz), where a network
# of the state has no delay left to fold into its gains (docs/likeness.md, "Where the pilot's
# texture comes from"); the state of 0.27 s earlier, interpolated between the frames of 0.2 and 0.3 s
# earlier, and the policy trained on it flies so (docs/likeness.md, "A delay between two frames").
# python -m training dataset LOGS... --out DATA.npz [--config this file]
# python -m training dataset LOGS... --out DATA.npz [--config this file]
vehicle_system: 1            # MAVLink system id of the vehicle
vehicle_component: 1         # MAV_COMP_ID_AUTOPILOT1
labels: rc                   # rc: RC_CHANNELS (who flew); shadow: DEBUG_VECT SHADOW; auto: shadow where present
label_lag_frames: 1          # label of x_k = first RC_CHANNELS with time_boot_ms > t_k (docs/ARCHITECTURE.md)
max_label_gap_s: 0.25        # drop a sample whose label is further away than this, s
perception_delay_s: 0.27     # pair each label with the state of 0.27 s earlier (0 in the default)
perception_delay_interpolated: true  # that state between the frames of 0.2 and 0.3 s ago (0.3 weighted 0.7)
reset_backjump_s: 0.0        # ATTITUDE time going back more than this = vehicle reset (new segment), s
pwm_valid_us: [800, 2200]    # RC values outside (0, 65535 = unused) invalidate a label
estimator:                   # must match the companion's position filter (flightmath.estimation)
  position_sigma_m: 0.05
  velocity_sigma_m_s: 0.05
  accel_sigma_m_s2: 30.0
mirror:
  enabled: true              # add the mirrored twin of every kept sample
resample:
  enabled: true
  threshold: 0.6             # keep every sample with ||u|| > 0.6
  keep_fraction: 0.5         # and a uniform 50 % of the rest
  seed: 0
