# A vessel on the reciprocal course on our track, holding it: we alter to starboard and pass
# port to port (rule 14).
name: loop_head_on
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
traffic:
  - {mmsi: 235100001, name: HEAD ON, length_m: 12.0, beam_m: 4.0, speed_mps: 2.5,
     start_xy_m: [0.0, 650.0], course_deg: 180.0}
task:
  goals:
    - {x_m: 0.0, y_m: 600.0, acceptance_radius_m: 8.0}
