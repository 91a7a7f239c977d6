# Ablation row "wide_starts": demonstrations that start off the track, off heading and
# farther from the first waypoint (up to 2.3 d instead of d), so the expert is seen
# recovering onto the track and flying towards waypoints farther than one leg away
# (task 3's legs grow to 2.36 d). Everything else as configs/bridge/eval.yaml.
initial_jitter:
  position_m: 2000.0     # std dev per horizontal axis, m
  alt_m: 100.0           # std dev, m
  heading_deg: 25.0      # std dev, deg
  airspeed_kcas: 5.0     # std dev, knots
  back_m: 20000.0        # up to 20 km farther back along the initial heading, m
