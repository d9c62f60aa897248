# papf-companion on the approach to Portsmouth Harbour, with a GeoJSON chart. Check it with
#   papf-companion check-config config/examples/portsmouth/service.yaml
# docs/deploy.md ("A real harbour: Portsmouth") walks through it; config/service.yaml
# explains every other key. Approximate geography, not for navigation.

connection:
  url: tcp:127.0.0.1:5760        # --connect overrides (the autopilot or mavlink-router)

origin: {lat_deg: 50.7870, lon_deg: -1.1050}   # local metres about this point (Southsea)

hull:                            # the own boat
  length_m: 2.0
  beam_m: 1.0
  antenna_forward_m: -0.6        # GPS antenna 0.6 m aft of the hull's centre
  antenna_starboard_m: 0.0

chart:
  file: portsmouth_entrance.geojson
  margin_m: 3.0                  # outlines grown by this for planning
  line_width_m: 10.0             # piers (LineStrings) without their own width_m
  point_radius_m: 25.0           # forts (Points) without their own radius_m
  simplify_tolerance_m: 1.0      # simplified outlines stay within 1 m of the drawn ones
  area: {south_deg: 50.735, west_deg: -1.165, north_deg: 50.815, east_deg: -1.045}

guidance:
  rate_hz: 5.0
  engagement: wait               # guide only while the operator has GUIDED + armed

goals:
  acceptance_radius_m: 10.0
  waypoints:
    - {lat_deg: 50.7935, lon_deg: -1.1098}     # inside the entrance, past the Round Tower

planner:
  variant: papf
  cruise_speed_mps: 2.0
  max_speed_mps: 2.0
  min_speed_mps: 0.8
  turn_rate_max_degps: 20.0

logs:
  dir: ../../../logs
