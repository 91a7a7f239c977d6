"""sim_bridge: a JSBSim fighter that behaves like a MAVLink fixed-wing autopilot.

``sim_bridge.vehicle`` is the in-process FDM (no networking); ``python -m
sim_bridge`` serves it as system 1 over UDP (see docs/sim_bridge.md).
"""
