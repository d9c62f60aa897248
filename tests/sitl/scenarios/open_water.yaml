# Two waypoints in open water with a light current: the service's plain job.
name: loop_open_water
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
task:
  goals:
    - {x_m: 0.0, y_m: 250.0, acceptance_radius_m: 8.0}
    - {x_m: 150.0, y_m: 400.0, acceptance_radius_m: 8.0}
