# Evaluation bridge (python -m training eval / demo): runs differ by seed through a
# seeded start perturbation, like the paper's non-deterministic real-time runs; the
# same seed reproduces a run exactly. Everything else is the default bridge.
initial_jitter:
  position_m: 100.0      # std dev per horizontal axis, m
  alt_m: 15.0            # std dev, m
  heading_deg: 2.0       # std dev, deg
  airspeed_kcas: 5.0     # std dev, knots
