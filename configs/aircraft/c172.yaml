# JSBSim Cessna 172P: a small, slow airframe (trims near 100 KCAS at about 74 % throttle
# at 1524 m). Not a fighter and not in the paper: it emulates the small aircraft a real
# ArduPlane SITL flies, for the throttle tests (issue 21; configs/bridge/small_airframe.yaml).
name: c172
jsbsim_model: c172p
description: JSBSim Cessna 172P (small airframe for the throttle-hold emulation).
stick_gain: {aileron: 1.0, elevator: 1.0, rudder: 1.0}
axis_sign: {aileron: 1, elevator: -1, rudder: -1}
added_mass_kg: 0.0
fuel_fraction: 1.0
fuel_freeze: true
throttle: null
properties: {}
