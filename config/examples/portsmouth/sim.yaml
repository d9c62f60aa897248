# The approach to Portsmouth Harbour from Southsea: the simulator's world and the companion's
# chart in one file. The obstacles come from portsmouth_entrance.geojson (`chart:` below),
# which the simulator (its truth) and the companion (its planning) both read. The direct line
# from the start to the goal inside the harbour cuts the corner at the Round Tower, so the
# boat has to round it and pass the ~280 m entrance between Old Portsmouth and Fort Blockhouse.
# Approximate geography, not for navigation (see README.md here).
name: portsmouth_entrance
home: {lat_deg: 50.7870, lon_deg: -1.1050, alt_m: 0.0, heading_deg: 335.0}
start: {lat_deg: 50.7870, lon_deg: -1.1050, heading_deg: 335.0}
chart:
  file: portsmouth_entrance.geojson
  line_width_m: 10.0             # piers without their own width_m
  point_radius_m: 25.0           # forts without their own radius_m
sensors: {gps_lock_time_s: 1.0}
params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
environment: {seed: 17, current_east_mps: 0.05}
truth: {rate_hz: 4.0, near_miss_m: 5.0}
task:                            # papf-companion demo: the goal inside the harbour entrance
  goals:
    - {x_m: -338.4, y_m: 723.1, acceptance_radius_m: 10.0}   # 50.7935 N, 1.1098 W
