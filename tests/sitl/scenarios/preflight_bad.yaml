# An autopilot that is not set up for guided operation on a boat: a car frame, no speed, no
# failsafe action, the companion's port on MAVLink 1 at 57600, and the GPS without a fix for
# the whole check.
name: preflight_bad
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
params:
  SIM_GPS_LOCK_S: 600.0
  SIM_EKF_SETTLE_S: 1.0
  FRAME_CLASS: 1
  WP_SPEED: 0.0
  FS_ACTION: 0
  FS_TIMEOUT: 30.0
  FS_GCS_ENABLE: 0
  FS_EKF_ACTION: 0
  SERIAL2_PROTOCOL: 1
  SERIAL2_BAUD: 57
