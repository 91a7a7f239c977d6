# Task 1 (paper section IV-A): clockwise pentagon, d = 15 km, 72 deg turns, 5000 ft.
name: task1
description: Clockwise pentagon; starts at a vertex heading north for the first waypoint.
origin: {lat_deg: 59.0, lon_deg: 18.0}
generator: polygon
polygon: {n_sides: 5, leg_m: 15000.0, turn_deg: 72.0, alt_m: 1524.0, clockwise: true, start_heading_deg: 0.0}
