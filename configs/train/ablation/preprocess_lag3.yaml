# Ablation row: the paper preprocessing (configs/train/preprocess.yaml) with a 3-frame label lag.
# python -m training dataset LOGS... --out DATA.npz --config configs/train/ablation/preprocess_lag3.yaml
vehicle_system: 1            # MAVLink system id of the vehicle
vehicle_component: 1         # MAV_COMP_ID_AUTOPILOT1
labels: rc                   # rc: RC_CHANNELS (who flew); shadow: DEBUG_VECT SHADOW; auto: shadow where present
label_lag_frames: 3          # ABLATION: reaction-time compensation (Isaac & Sammut 2003): label = the stick 3 frames later
max_label_gap_s: 0.35        # ABLATION: the label 3 frames (0.3 s) on must not count as a gap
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
