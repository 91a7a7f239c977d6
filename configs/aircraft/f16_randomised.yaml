# Dynamics randomisation (issue 20): the JSBSim F-16 whose control effectiveness and mass
# differ from episode to episode, each episode's variant drawn from its seed
# (sim_bridge.aircraft.draw_variant; the bridge's log names it). Demonstrations and DAgger
# flights on it show the clone the responses of a family of F-16s, so that it meets a new
# airframe with more than one aircraft's habits. The transfer targets lie outside every
# range: the heavy F-16 (configs/aircraft/f16_heavy_sluggish.yaml) has aileron x0.5,
# elevator x0.7 and 1500 kg more; the F-15 is another model.
name: f16_randomised
jsbsim_model: f16
description: JSBSim F-16 with per-episode control effectiveness and mass (dynamics randomisation).
stick_gain: {aileron: 1.0, elevator: 1.0, rudder: 1.0}
axis_sign: {aileron: 1, elevator: -1, rudder: -1}
added_mass_kg: 0.0
fuel_fraction: 1.0
fuel_freeze: true
throttle: null
properties: {}
randomise:
  aileron: [0.7, 1.3]          # x the stick gain, uniform
  elevator: [0.8, 1.2]
  rudder: [0.8, 1.2]
  added_mass_kg: [-500.0, 1000.0]
