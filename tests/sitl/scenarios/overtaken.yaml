# A faster vessel coming up from dead astern on our track (a collision course if it held it):
# as the overtaking vessel it keeps clear, altering to starboard to pass some 40 m off our
# starboard side; we are the stand-on vessel and keep our course and speed.
name: loop_overtaken
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0}
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 5, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
traffic:
  - {mmsi: 235100004, name: OVERTAKER, length_m: 12.0, beam_m: 4.0, speed_mps: 3.0,
     route: [[0.0, -240.0], [0.0, 20.0], [50.0, 110.0], [50.0, 900.0]]}
task:
  goals:
    - {x_m: 0.0, y_m: 600.0, acceptance_radius_m: 8.0}
