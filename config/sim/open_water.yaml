# Open water: no obstacles, no traffic, light current. Also the reference for every key.
# Units are in the key names: _m metres, _mps metres/second, _deg degrees, _s seconds, _hz hertz.
# Local coordinates are metres about `home`: x_m east, y_m north.
# Headings and courses are compass degrees: 0 = north, 90 = east, clockwise.

name: open_water                 # text, shown in logs (default: the file name)
description: Open water in the Solent, light east-going current.   # free text

home:                            # the local-frame origin and the autopilot's home point
  lat_deg: 50.7800               # WGS84 latitude, -89..89 degrees
  lon_deg: -1.2000               # WGS84 longitude, -180..180 degrees
  alt_m: 0.0                     # height above the WGS84 ellipsoid, -500..9000 m (default 0)
  heading_deg: 0.0               # default start heading, 0..<360 degrees (default 0)

start:                           # own-ship initial state; give x_m/y_m OR lat_deg/lon_deg
  x_m: 0.0                       # metres east of home, -1e5..1e5 (default 0)
  y_m: 0.0                       # metres north of home, -1e5..1e5 (default 0)
  # lat_deg: 50.78               # alternative to x_m/y_m
  # lon_deg: -1.20
  heading_deg: 0.0               # compass heading, 0..<360 degrees (default home.heading_deg)
  speed_mps: 0.0                 # initial forward speed through the water, 0..20 m/s (default 0)

obstacles: []                    # static obstacles for the ground-truth checks (see other files)

traffic: []                      # AIS vessels (see islands_traffic.yaml)

environment:
  current_east_mps: 0.10         # water current, east component, -5..5 m/s (default 0)
  current_north_mps: 0.0         # water current, north component, -5..5 m/s (default 0)
  current_variation_mps: 0.0     # amplitude of a slow sinusoidal change of current speed, 0..5 m/s
  current_variation_period_s: 600.0   # period of that change, 1..1e6 s (default 600)
  wind:
    speed_mps: 4.0               # wind speed, 0..60 m/s (default 0)
    from_deg: 225.0              # direction the wind blows FROM, compass, 0..<360 degrees
  gps_noise_std_m: 0.3           # white noise on each GPS fix, per axis, 0..50 m (default 0.3)
  gps_walk_std_mps: 0.05         # GPS error random walk, per axis, 0..5 m/sqrt(s) (default 0.05)
  gps_walk_max_m: 2.0            # bound on the random-walk error, per axis, 0..100 m (default 2)
  gps_vel_noise_std_mps: 0.05    # white noise on GPS velocity, per axis, 0..5 m/s (default 0.05)
  compass_noise_std_deg: 1.0     # white noise on the compass, 0..30 degrees (default 1)
  seed: 1                        # random seed, integer >= 0 (default 0); --seed overrides it

sensors:
  gps_lock_time_s: 10.0          # simulated time to the first 3-D fix, 0..3600 s (default 10)
  gps_rate_hz: 5.0               # GPS / compass sample rate, 0<..50 Hz (default 5)

boat:                            # own-ship model; every key optional (defaults: a 2 m USV)
  top_speed_mps: 3.0             # steady speed at full throttle, 0.1..20 m/s
  max_accel_mps2: 0.8            # acceleration from rest at full throttle, 0.01..5 m/s^2
  linear_drag_fraction: 0.3      # linear share of the drag at top speed, 0..1
  reverse_thrust_ratio: 0.5      # astern thrust / ahead thrust, 0..1
  max_turn_rate_degps: 35.0      # turn-rate limit (and full-steering turn rate), 1..180 deg/s
  yaw_time_constant_s: 0.8       # Nomoto time constant T, 0.05..20 s
  steer_full_speed_mps: 1.0      # speed from which steering is fully effective, 0.05..20 m/s
  sway_drift_coeff_s: 0.1        # steady sway = -coeff * u * r, 0..2 s
  sway_time_constant_s: 1.0      # sway settling time, 0.05..20 s
  wind_drift_coeff: 0.02         # leeway as a fraction of wind velocity, 0..0.2
  length_m: 2.0                  # hull length for the truth hull, 0.2..50 m
  beam_m: 1.0                    # hull beam for the truth hull, 0.1..20 m

params:                          # autopilot parameter overrides, NAME: number (passed through)
  WP_SPEED: 2.0                  # m/s; the firmware's default (ArduPilot's SITL files set 5)

truth:
  rate_hz: 2.0                   # truth state records per simulated second, 0<..100 Hz (default 2)
  near_miss_m: 5.0               # hull-to-hull near-miss distance, 0..1000 m (default 5)
  check_rate_hz: 10.0            # collision / near-miss checks per second, 0<..100 Hz (default 10)
