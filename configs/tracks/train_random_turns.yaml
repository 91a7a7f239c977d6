# A training track (never an evaluation task): DAgger flights of a recipe whose `dagger:`
# block names it (`track: configs/tracks/train_random_turns.yaml`) fly a new draw of it each,
# seeded by the flight's bridge seed (training/experiments/dagger.py). Ten waypoints; the first
# leg 10 km north (d, as on task 3), then each turn 10 to 80 deg to the left or the right with
# equal odds (so half of them reverse the last turn, as all of task 3's do, and half carry it
# on, as tasks 1 and 2's do) and each leg 10 to 20 km (task 1's legs are 15 km, task 3's 10 to
# 23.6 km). The eval tasks' own turns (72 deg on tasks 1-2, 9 to 57 deg reversing on task 3)
# lie inside these ranges; no eval track is ever flown in training.
name: train_random_turns
description: Ten waypoints of random turns (10-80 deg, either side) and legs (10-20 km); one draw per seed.
origin: {lat_deg: 59.0, lon_deg: 18.0}
generator: random_turns
random_turns: {n_waypoints: 10, leg_m: 10000.0, leg_m_max: 20000.0, turn_deg_min: 10.0, turn_deg_max: 80.0, alt_m: 1524.0, seed: 0}
