# Three vessels at once, each on a collision course with our direct track if we held it:
# one crossing from port (we stand on until it comes too close, rule 17), one crossing from
# starboard (we give way and pass astern) and one head-on (port to port), all within a
# minute of each other. An islet to starboard hems in the alteration: we pass it inside the
# planner's repulsive range while the vessels are close.
name: loop_three_vessels
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
obstacles:
  - name: islet
    circle: {x_m: 100.0, y_m: 270.0, radius_m: 20.0}
traffic:
  - {mmsi: 235100011, name: HEAD ON, length_m: 12.0, beam_m: 4.0, speed_mps: 2.0,
     start_xy_m: [-3.0, 700.0], course_deg: 180.0}
  - {mmsi: 235100012, name: FROM STARBOARD, length_m: 15.0, beam_m: 5.0, speed_mps: 2.0,
     start_xy_m: [330.0, 310.0], course_deg: 270.0}
  - {mmsi: 235100013, name: FROM PORT, length_m: 12.0, beam_m: 4.0, speed_mps: 1.5,
     start_xy_m: [-202.0, 250.0], course_deg: 90.0}
task:
  goals:
    - {x_m: 0.0, y_m: 650.0, acceptance_radius_m: 8.0}
