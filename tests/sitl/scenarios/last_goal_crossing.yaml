# A ship crossing from starboard on a course that runs over the last goal some 40 s after we
# reach it: clear of us while we are under way (CPA about 70 m), but a boat that stops at the
# goal is in its path.
name: loop_last_goal_crossing
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
traffic:
  - {mmsi: 235180001, name: OVER THE GOAL, length_m: 30.0, beam_m: 8.0, speed_mps: 4.0,
     start_xy_m: [580.0, 200.0], course_deg: 270.0}
task:
  goals:
    - {x_m: 0.0, y_m: 200.0, acceptance_radius_m: 8.0}
