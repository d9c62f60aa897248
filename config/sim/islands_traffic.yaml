# Two islands on the way north (one round, one a concave crescent whose cup faces the boat, the
# classic potential-field trap) and two AIS vessels: one head-on, one crossing from starboard.
# The intended task: start at home heading north, reach about (0, 1000). See open_water.yaml for
# every key and its units; local coordinates are metres about home (x east, y north).

name: islands_traffic

home: {lat_deg: 50.7800, lon_deg: -1.2000, alt_m: 0.0, heading_deg: 0.0}

start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 0.0}

obstacles:
  - name: round_island           # a circle: centre x_m/y_m (m), radius_m (m)
    circle: {x_m: 10.0, y_m: 250.0, radius_m: 30.0}
  - name: crescent_reef          # a polygon [[x_m, y_m], ...]: a crescent open to the south
    polygon:
      - [60.6, 615.0]
      - [68.9, 637.8]
      - [68.9, 662.2]
      - [60.6, 685.0]
      - [45.0, 703.6]
      - [23.9, 715.8]
      - [0.0, 720.0]
      - [-23.9, 715.8]
      - [-45.0, 703.6]
      - [-60.6, 685.0]
      - [-68.9, 662.2]
      - [-68.9, 637.8]
      - [-60.6, 615.0]
      - [-39.0, 627.5]
      - [-44.3, 642.2]
      - [-44.3, 657.8]
      - [-39.0, 672.5]
      - [-28.9, 684.5]
      - [-15.4, 692.3]
      - [0.0, 695.0]
      - [15.4, 692.3]
      - [28.9, 684.5]
      - [39.0, 672.5]
      - [44.3, 657.8]
      - [44.3, 642.2]
      - [39.0, 627.5]

traffic:
  - mmsi: 235000001              # 9-digit MMSI
    name: HEAD ON                # AIS name, at most 20 characters
    callsign: MHDO1              # optional, at most 7 characters
    length_m: 12.0               # hull length, 0<..500 m
    beam_m: 4.0                  # hull beam, 0<..80 m
    start_time_s: 80.0           # lies stopped at its first waypoint until then, s
    speed_mps: 2.5               # constant speed once under way, 0..30 m/s
    # waypoints [[x_m, y_m], ...]; stops at the last. Southbound on the own ship's track (meets
    # a 2 m/s own ship near y = 340 m at t ~ 170 s), then clears the round island to the west.
    route: [[0.0, 560.0], [0.0, 320.0], [-60.0, 240.0], [-60.0, -300.0]]
    nav_status: 0                # AIS navigational status 0..15 (default 0, under way)
    ship_type: 37                # AIS ship type 0..255 (37 = pleasure craft; default 0)
  - mmsi: 235000002
    name: CROSSER
    length_m: 20.0
    beam_m: 6.0
    start_time_s: 25.0
    speed_mps: 2.5
    start_xy_m: [500.0, 450.0]   # constant course and speed from this point
    course_deg: 270.0            # compass degrees: heading west, crossing from starboard;
                                 # crosses x = 0 at t = 225 s, when a 2 m/s own ship is there

environment:
  current_east_mps: 0.0
  current_north_mps: 0.0
  seed: 7

params:
  WP_SPEED: 2.0

truth:
  rate_hz: 2.0
  near_miss_m: 5.0

task:                            # the companion's job here (papf-companion demo reads it; the
  goals:                         # simulator ignores it): waypoints as in the service config
    - {x_m: 0.0, y_m: 1000.0, acceptance_radius_m: 10.0}
