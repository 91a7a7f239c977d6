# ABLATION (issue 19, "state that carries the pilot's dynamics"; docs/likeness.md): the default
# dataset config (configs/train/preprocess.yaml) with the previous stick appended to the state,
# 15 inputs. A departure from the paper's 12-D state: a pilot's next input depends on its last.
# python -m training dataset LOGS... --out DATA.npz --config configs/train/preprocess_previous_stick.yaml
vehicle_system: 1            # MAVLink system id of the vehicle
vehicle_component: 1         # MAV_COMP_ID_AUTOPILOT1
labels: rc                   # rc: RC_CHANNELS (who flew); shadow: DEBUG_VECT SHADOW; auto: shadow where present
label_lag_frames: 1          # label of x_k = first RC_CHANNELS with time_boot_ms > t_k (docs/ARCHITECTURE.md)
max_label_gap_s: 0.25        # drop a sample whose label is further away than this, s
previous_stick: true         # x += the stick the vehicle reported at the frame (u_(k-1)); the companion feeds its last command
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
