# The JSBSim F-16 with stick shaping, as real fighter sticks have: the aileron commands
# half and the elevator a quarter of the plain model's surface per unit of stick, so a
# pilot's deliberate inputs are larger beside the same hand tremor, and a small stick
# error moves the aircraft less. The airframe is the plain f16's (same JSBSim model,
# mass, fuel, trim). Used by the bcpilot recipe (docs/training.md, "The bcpilot recipe");
# the paper row flies the plain f16.
name: f16_shaped
jsbsim_model: f16
description: JSBSim F-16 with stick shaping (aileron x0.5, elevator x0.25 per unit stick).
stick_gain: {aileron: 0.5, elevator: 0.25, rudder: 1.0}
axis_sign: {aileron: 1, elevator: -1, rudder: -1}
added_mass_kg: 0.0
fuel_fraction: 1.0
fuel_freeze: true
throttle: null
properties: {}
