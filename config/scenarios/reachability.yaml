# The reachability experiment: one convex, flat-faced island (40 m deep, 100 m wide) and
# eleven goals 25 m apart on a line 130 m behind it, from 125 m south to 125 m north of the
# start's line. The paper notes TAPF is trapped where start, obstacle and goal line up and
# the obstacle is 'not round enough'; a rectangle is the plainest such island.
name: reachability
description: Flat-faced island, one start, eleven goals behind it.
variant: papf
dt_s: 0.2
max_steps: 5000
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 2.0}
goals:
  - {x_m: 300.0, y_m: -125.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: -100.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: -75.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: -50.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: -25.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: 0.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: 25.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: 50.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: 75.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: 100.0, acceptance_radius_m: 5.0}
  - {x_m: 300.0, y_m: 125.0, acceptance_radius_m: 5.0}
obstacles:
  - name: island
    polygon: [[130.0, -50.0], [170.0, -50.0], [170.0, 50.0], [130.0, 50.0]]
planner: {}
