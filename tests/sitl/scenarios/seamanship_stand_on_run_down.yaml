# A vessel from our port beam at our own speed on a collision course, which never gives way.
# The field reports: the planner stood on, turned onto the vessel's course at imminence, ran
# ahead of its bow and was stopped there by the no-progress watchdog. Rule 17: stand on,
# then act alone (never to port for a vessel on the port side) and pass clear.
name: loop_seamanship_stand_on_run_down
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
traffic:
  - {mmsi: 235170001, name: NO GIVE WAY, length_m: 15.0, beam_m: 5.0, speed_mps: 2.0,
     start_xy_m: [-300.0, 300.0], course_deg: 90.0}
task:
  goals:
    - {x_m: 0.0, y_m: 650.0, acceptance_radius_m: 8.0}
