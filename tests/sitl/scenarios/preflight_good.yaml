# An autopilot set up as docs/deploy.md recommends, with one AIS vessel in range: every
# `papf-companion preflight` check passes.
name: preflight_good
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
params:
  SIM_GPS_LOCK_S: 1.0
  SIM_EKF_SETTLE_S: 1.0
  WP_SPEED: 4.0
  FS_ACTION: 2
  FS_GCS_ENABLE: 1
  FS_EKF_ACTION: 1
  SERIAL2_PROTOCOL: 2
  SERIAL2_BAUD: 921
traffic:
  - {mmsi: 235100021, name: PASSING, length_m: 12.0, beam_m: 4.0, speed_mps: 2.0,
     start_xy_m: [200.0, 400.0], course_deg: 270.0}
