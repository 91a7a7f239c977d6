# A training track (never an evaluation task; issue 19, task 3's steep reversals):
# configs/tracks/train_random_turns.yaml with every turn reversing the last one, a zig-zag of
# random turns. The same draws of sizes (10 to 80 deg) and legs (10 to 20 km) per seed; only
# the sides differ: the first turn's at even odds, each later one the other way. Task 3's turns
# (9 to 57 deg, every one reversing) lie inside it; the evaluation track itself is never flown.
# A DAgger flight gets a new draw seeded by its bridge seed (training/experiments/dagger.py).
name: train_reversing_turns
description: Ten waypoints of random turns (10-80 deg), each reversing the last, and legs (10-20 km); one draw per seed.
origin: {lat_deg: 59.0, lon_deg: 18.0}
generator: random_turns
random_turns: {n_waypoints: 10, leg_m: 10000.0, leg_m_max: 20000.0, turn_deg_min: 10.0, turn_deg_max: 80.0, alt_m: 1524.0, seed: 0, reverse_share: 1.0}
