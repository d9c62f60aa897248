# Table 1 of the paper: one round island between start and goal, all four planner variants.
# Local ENU metres (x east, y north). The island sits 5 m north of the straight line so the
# run is not the degenerate collinear case (that case is the reachability experiment's).
name: table1
description: One round island (radius 40 m) halfway along a 400 m leg.
variant: papf          # tapf | al | al_va | papf; `plan --variant` overrides
dt_s: 0.2              # planner period, s (5 Hz, the service's default rate)
max_steps: 5000        # step cap: 1000 s of simulated time
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 2.0}   # heading: ENU, CCW from east
goal: {x_m: 400.0, y_m: 0.0, acceptance_radius_m: 5.0}
obstacles:
  - name: island
    circle: {x_m: 200.0, y_m: 5.0, radius_m: 40.0}
planner: {}            # all defaults (PlannerParams); see docs/reproduction.md
