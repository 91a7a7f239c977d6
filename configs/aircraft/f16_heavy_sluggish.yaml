# Example of a third FDM made without code: the F-16 with half the aileron
# effectiveness, 70 % elevator and 1500 kg of extra mass.
name: f16_heavy_sluggish
jsbsim_model: f16
description: F-16 with reduced control effectiveness and extra mass (modifier example).
stick_gain: {aileron: 0.5, elevator: 0.7, rudder: 1.0}
added_mass_kg: 1500.0
fuel_fraction: 1.0
fuel_freeze: true     # constant mass; the tanks would run dry before 9 laps of task 1
throttle: null
properties: {}
