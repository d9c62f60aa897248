# Open water with a short boot, for process tests whose subject is not the boot itself.
# (The default boot takes 25 simulated seconds: GPS lock 10 s, EKF settle 15 s.)
name: fast_boot
home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
params:
  SIM_GPS_LOCK_S: 1.0
  SIM_EKF_SETTLE_S: 1.0
