# A vessel 33 m off our port beam on our course at our speed; the goal lies across its track.
# The field reports: the planner ran alongside it for minutes (the CPA says nothing at zero
# relative speed). Treat it as an encounter: slow, let it draw ahead, pass astern.
name: loop_seamanship_shadowing
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
traffic:
  - {mmsi: 235170002, name: ALONGSIDE, length_m: 20.0, beam_m: 6.0, speed_mps: 2.0,
     start_xy_m: [-33.0, 0.0], course_deg: 0.0}
task:
  goals:
    - {x_m: -400.0, y_m: 900.0, acceptance_radius_m: 8.0}
