# Two slow ships crossing ahead near the beam, one from each side, and a third closing from
# the starboard bow: the three-ship crossing of the field reports (chatter, a turn onto the
# third ship's course, a stop in front of its bow).
name: loop_seamanship_three_ship_crossing
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
traffic:
  - {mmsi: 235170011, name: SLOW FROM PORT, length_m: 30.0, beam_m: 8.0, speed_mps: 0.6,
     start_xy_m: [-60.0, 120.0], course_deg: 90.0}
  - {mmsi: 235170012, name: SLOW FROM STARBOARD, length_m: 30.0, beam_m: 8.0, speed_mps: 0.6,
     start_xy_m: [70.0, 150.0], course_deg: 270.0}
  - {mmsi: 235170013, name: FROM STARBOARD BOW, length_m: 40.0, beam_m: 10.0, speed_mps: 2.5,
     start_xy_m: [250.0, 450.0], course_deg: 250.0}
task:
  goals:
    - {x_m: 0.0, y_m: 900.0, acceptance_radius_m: 8.0}
