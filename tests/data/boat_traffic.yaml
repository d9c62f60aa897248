# The world of the recorded test logs (tests/data/record_tlogs.py): open water off the Solent
# with six AIS vessels on straight courses or at anchor, none closer than a few hundred metres
# to where the own ship goes. Speeds are chosen for every AIS reporting interval: over 23 kn
# (2 s), over 14 kn (6 s), under way (10 s), at anchor (180 s), and one that gets under way
# late (reported at once when it starts). WP_SPEED 4 makes guided thrust 0.5 mean 2 m/s.

name: boat_traffic

home: {lat_deg: 50.7800, lon_deg: -1.2000, alt_m: 0.0, heading_deg: 0.0}

start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_mps: 0.0}

traffic:
  - {mmsi: 235200001, name: FAST FERRY, callsign: MFFY1, length_m: 40.0, beam_m: 10.0,
     speed_mps: 12.5, start_xy_m: [1500.0, 900.0], course_deg: 270.0, ship_type: 60}
  - {mmsi: 235200002, name: PILOT CUTTER, length_m: 15.0, beam_m: 5.0, speed_mps: 8.0,
     start_xy_m: [-900.0, -600.0], course_deg: 80.0, ship_type: 50}
  - {mmsi: 235200003, name: YACHT, length_m: 11.0, beam_m: 3.5, speed_mps: 2.5,
     start_xy_m: [-400.0, 300.0], course_deg: 300.0, ship_type: 36}
  - {mmsi: 235200004, name: DREDGER, length_m: 60.0, beam_m: 12.0, speed_mps: 0.0,
     start_xy_m: [600.0, -500.0], course_deg: 0.0, nav_status: 1, ship_type: 33}
  - {mmsi: 235200005, name: TUG, length_m: 25.0, beam_m: 8.0, start_time_s: 60.0,
     speed_mps: 3.0, route: [[300.0, 600.0], [300.0, 1500.0]], ship_type: 52}
  - {mmsi: 235200006, name: FISHER, length_m: 18.0, beam_m: 6.0, speed_mps: 3.5,
     start_xy_m: [-600.0, -300.0], course_deg: 200.0, ship_type: 30}

environment:
  current_east_mps: 0.05
  current_north_mps: 0.0
  seed: 11

params:
  WP_SPEED: 4.0
