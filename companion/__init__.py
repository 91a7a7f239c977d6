"""The companion computer: telemetry -> StatePipeline -> Policy -> RC_CHANNELS_OVERRIDE.

Run ``python -m companion --help``. The process talks to any MAVLink vehicle
(the project's sim_bridge, ArduPilot SITL, a real autopilot in MANUAL) with
pymavlink, builds the paper's 12-D state with ``flightmath.pipeline`` and
flies a policy: ``bc`` (an exported network), ``expert`` (the synthetic
human-like pilot that makes the demonstrations) or ``neutral``.
"""
