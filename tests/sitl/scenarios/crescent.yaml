# A crescent reef whose cup (open to the south) faces the boat: the classic trap.
name: loop_crescent
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
obstacles:
  - name: crescent_reef
    polygon: [[60.6, 215.0], [68.9, 237.8], [68.9, 262.2], [60.6, 285.0], [45.0, 303.6],
              [23.9, 315.8], [0.0, 320.0], [-23.9, 315.8], [-45.0, 303.6], [-60.6, 285.0],
              [-68.9, 262.2], [-68.9, 237.8], [-60.6, 215.0], [-39.0, 227.5], [-44.3, 242.2],
              [-44.3, 257.8], [-39.0, 272.5], [-28.9, 284.5], [-15.4, 292.3], [0.0, 295.0],
              [15.4, 292.3], [28.9, 284.5], [39.0, 272.5], [44.3, 257.8], [44.3, 242.2],
              [39.0, 227.5]]
task:
  goals:
    - {x_m: 0.0, y_m: 500.0, acceptance_radius_m: 8.0}
