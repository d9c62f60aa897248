# A round island of 30 m radius square on the direct line to the goal.
name: loop_one_island
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
obstacles:
  - name: island
    circle: {x_m: 0.0, y_m: 220.0, radius_m: 30.0}
task:
  goals:
    - {x_m: 0.0, y_m: 450.0, acceptance_radius_m: 8.0}
