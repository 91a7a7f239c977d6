# Demonstration flights of the bcpilot recipe (configs/study/default.yaml, recipe "bcpilot";
# docs/training.md, "The bcpilot recipe"). The expert flies task 1 as in the paper, but
#  - every flight starts off the track, off heading, off altitude and up to 2.3 legs from
#    the first waypoint (the ablation's wide_starts: the expert is seen recovering onto the
#    track and flying to waypoints farther than one leg away, as task 3 needs), and
#  - the bridge perturbs the control surfaces with seeded pulses (DART, the ablation's
#    dart row); RC_CHANNELS stays the pilot's input, the label.
#   python -m sim_bridge --mission configs/tracks/task1.yaml --clock lockstep \
#       --config configs/bridge/bcpilot_demonstrations.yaml --seed N
initial_jitter:
  position_m: 2000.0     # std dev per horizontal axis, m
  alt_m: 300.0           # std dev, m
  alt_limit_m: 550.0     # clipped: every start inside the 600 m altitude band
  heading_deg: 25.0      # std dev, deg
  airspeed_kcas: 5.0     # std dev, knots
  back_m: 20000.0        # up to 20 km farther back along the initial heading, m
surface_disturbance:
  rate_hz: 0.1           # a pulse every ~10 s of flight
  duration_s: [0.5, 1.5]
  amplitude: [0.25, 0.1, 0.0]   # aileron 0.25 ~ 40 deg/s roll rate on the F-16's FBW; elevator 0.1 ~ 1.3 g
  start_after_s: 5.0
