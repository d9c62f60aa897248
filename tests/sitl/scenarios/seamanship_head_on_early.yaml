# A vessel on the reciprocal course 800 m ahead. The field reports: the first alteration came
# late (median TCPA 116 s) and small. Rule 8: early and substantial (>= 30 deg) to starboard.
name: loop_seamanship_head_on_early
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
traffic:
  - {mmsi: 235170021, name: HEAD ON FAR, length_m: 25.0, beam_m: 7.0, speed_mps: 3.0,
     start_xy_m: [0.0, 800.0], course_deg: 180.0}
task:
  goals:
    - {x_m: 0.0, y_m: 900.0, acceptance_radius_m: 8.0}
