# One long leg with an islet on the direct line, for the operations tests (an operator's mode
# changes, a link outage, withheld positions, a signal): whatever happens to the link early on,
# the resumed guidance must still take the boat round the islet to the goal.
name: loop_ops_islet_ahead
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 11, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
obstacles:
  - name: islet
    circle: {x_m: 0.0, y_m: 260.0, radius_m: 20.0}
task:
  goals:
    - {x_m: 0.0, y_m: 400.0, acceptance_radius_m: 8.0}
