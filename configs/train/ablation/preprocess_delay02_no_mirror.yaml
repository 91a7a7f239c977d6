# ABLATION (issue 19): configs/train/ablation/preprocess_delay02.yaml (a perception delay of
# 0.2 s) without the mirrored twins. The expert flies the two directions differently (its
# aileron moves 0.114 per frame clockwise and 0.150 counter-clockwise on the report flights:
# the aircraft's loop is not symmetric), and a mirrored twin claims it does in a left turn the
# mirror of what it does in a right one, so a clone trained on mirrored data is the same both
# ways. A departure from the paper (its step 2 mirrors every kept sample); the counter-clockwise
# turns it learns come from the DAgger flights (random-turn tracks turn both ways).
# python -m training dataset LOGS... --out DATA.npz [--config this file]
vehicle_system: 1            # MAVLink system id of the vehicle
vehicle_component: 1         # MAV_COMP_ID_AUTOPILOT1
labels: rc                   # rc: RC_CHANNELS (who flew); shadow: DEBUG_VECT SHADOW; auto: shadow where present
label_lag_frames: 1          # label of x_k = first RC_CHANNELS with time_boot_ms > t_k (docs/ARCHITECTURE.md)
max_label_gap_s: 0.25        # drop a sample whose label is further away than this, s
perception_delay_s: 0.2      # pair each label with the state of 0.2 s earlier (0 in the default)
reset_backjump_s: 0.0        # ATTITUDE time going back more than this = vehicle reset (new segment), s
pwm_valid_us: [800, 2200]    # RC values outside (0, 65535 = unused) invalidate a label
estimator:                   # must match the companion's position filter (flightmath.estimation)
  position_sigma_m: 0.05
  velocity_sigma_m_s: 0.05
  accel_sigma_m_s2: 30.0
mirror:
  enabled: false             # no mirrored twins (the paper and the default: true)
resample:
  enabled: true
  threshold: 0.6             # keep every sample with ||u|| > 0.6
  keep_fraction: 0.5         # and a uniform 50 % of the rest
  seed: 0
