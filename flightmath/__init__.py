"""Pure flight math shared by the bridge, the companion and training.

Nothing in this package does I/O: no sockets, files, JSBSim or pymavlink.
Every function is a function of numbers and arrays, so flight and training
compute exactly the same thing. Equation numbers refer to ``SPEC.md``.

Modules:
    frames      eq. 3 rotation, Euler-angle rates, angle wrapping
    geo         flat-earth lat/lon <-> local (east, north, up) metres
    sticks      u in [-1, 1] <-> RC PWM microseconds
    tracks      the paper's task tracks (generated from their parameters)
    features    the 12-D state (eq. 7-11), waypoint sequencing, mirroring
    estimation  Kalman smoothing of position/velocity (filterpy)
    metrics     d-bar (eq. 12), d-bar tau* (eq. 13), bootstrap spread
    mlp         numpy inference for an exported policy network
"""
