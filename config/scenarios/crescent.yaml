# The concave-obstacle experiment: a crescent island whose bay opens toward the start, on the
# straight line to the goal. Outer disc radius 60 m at (200, 0) minus a 55 m disc shifted 30 m
# toward the start: horn tips at (175.4, +/-54.7), a bay 109 m across and 50 m deep.
name: crescent
description: Crescent island opening toward the start; TAPF falls into the bay.
variant: papf
dt_s: 0.2
max_steps: 5000
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 2.0}
goal: {x_m: 400.0, y_m: 0.0, acceptance_radius_m: 5.0}
obstacles:
  - name: crescent
    crescent:
      x_m: 200.0
      y_m: 0.0
      outer_radius_m: 60.0
      inner_radius_m: 55.0
      inner_offset_m: 30.0
      opening_deg: 180.0     # ENU direction of the bay's mouth: west, toward the start
planner: {}
