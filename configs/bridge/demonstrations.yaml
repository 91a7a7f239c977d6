# Demonstration flights of the bcpilot recipe (configs/study/default.yaml, recipe
# "bcpilot"): the expert flies as in configs/bridge/eval.yaml, but the bridge perturbs
# the control surfaces with seeded pulses (DART) and the starts are wider, so the
# demonstrations show recoveries. RC_CHANNELS stays the pilot's input (the label).
#   python -m sim_bridge --mission configs/tracks/task1.yaml --clock lockstep \
#       --config configs/bridge/demonstrations.yaml --seed N
initial_jitter:
  position_m: 100.0      # std dev per horizontal axis, m
  alt_m: 15.0            # std dev, m
  heading_deg: 2.0       # std dev, deg
  airspeed_kcas: 5.0     # std dev, knots
surface_disturbance:
  rate_hz: 0.1           # a pulse every ~10 s of flight
  duration_s: [0.5, 1.5]
  amplitude: [0.25, 0.06, 0.0]   # aileron 0.25 ~ 40 deg/s roll rate on the F-16's FBW; elevator 0.06 ~ 0.8 g
  start_after_s: 5.0
