# Task 2: task 1 mirrored about the global y-axis, so the first turn is to the left.
name: task2
description: Counter-clockwise pentagon (task 1 mirrored about the y-axis).
origin: {lat_deg: 59.0, lon_deg: 18.0}
generator: polygon
polygon: {n_sides: 5, leg_m: 15000.0, turn_deg: 72.0, alt_m: 1524.0, clockwise: true, start_heading_deg: 0.0}
mirror_about_y: true
