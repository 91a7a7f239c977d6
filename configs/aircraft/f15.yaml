# JSBSim F-15: trims at the same condition, responds clearly differently to the
# same stick (aileron 0.5 held 1 s: about 36 deg/s roll rate vs the F-16's 90;
# a much stronger rudder). The transfer experiment's second aircraft.
name: f15
jsbsim_model: f15
description: JSBSim McDonnell Douglas F-15 (transfer target).
stick_gain: {aileron: 1.0, elevator: 1.0, rudder: 1.0}
axis_sign: {aileron: 1, elevator: -1, rudder: -1}
added_mass_kg: 0.0
fuel_fraction: 1.0
fuel_freeze: true     # constant mass; the tanks would run dry before 9 laps of task 1
throttle: null
properties: {}
