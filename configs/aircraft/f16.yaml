# JSBSim F-16 (the default fighter). Stable hands-off at 1524 m / 500 KCAS
# (slow spiral); aileron 0.5 held 1 s gives about 90 deg/s roll rate.
name: f16
jsbsim_model: f16
description: JSBSim General Dynamics F-16 (default fighter).
stick_gain: {aileron: 1.0, elevator: 1.0, rudder: 1.0}
axis_sign: {aileron: 1, elevator: -1, rudder: -1}
added_mass_kg: 0.0
fuel_fraction: 1.0
fuel_freeze: true     # constant mass; the tanks would run dry before 9 laps of task 1
throttle: null        # null: keep the throttle the trim found (about 0.35)
properties: {}        # extra JSBSim properties, e.g. {"fcs/yaw-damper-enable": 0}
