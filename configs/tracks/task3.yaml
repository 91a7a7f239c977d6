# Task 3: zig-zag, alpha_j = 3, -6, 9, ..., -30 deg, lambda_j = d * 1.1^(j-1), d = 10 km. Flown once.
name: task3
description: Zig-zag of ten waypoints with growing legs and turns (about 3 to 70 deg).
origin: {lat_deg: 59.0, lon_deg: 18.0}
generator: zigzag
zigzag: {n_waypoints: 10, leg_m: 10000.0, alpha_step_deg: 3.0, growth: 1.1, alt_m: 1524.0}
