# A vessel crossing from port on a collision course, which gives way (turns to starboard and
# passes astern of us): we are the stand-on vessel and keep our course and speed.
name: loop_crossing_port
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
traffic:
  - {mmsi: 235100003, name: FROM PORT, length_m: 15.0, beam_m: 5.0, speed_mps: 2.0,
     route: [[-320.0, 320.0], [-140.0, 320.0], [-40.0, 180.0], [200.0, 100.0]]}
task:
  goals:
    - {x_m: 0.0, y_m: 600.0, acceptance_radius_m: 8.0}
