# A harbour approach described entirely in lat/lon: a breakwater polygon and a moored vessel,
# plus a patrol boat looping a route. See open_water.yaml for every key and its units.

name: harbour_ll

home: {lat_deg: 50.7800, lon_deg: -1.2000, alt_m: 0.0, heading_deg: 90.0}

start: {lat_deg: 50.7800, lon_deg: -1.2000, heading_deg: 90.0}

obstacles:
  - name: breakwater             # polygon_ll: [[lat_deg, lon_deg], ...]
    polygon_ll:
      - [50.7812, -1.1985]
      - [50.7812, -1.1960]
      - [50.7809, -1.1960]
      - [50.7809, -1.1985]

traffic:
  - mmsi: 232000777
    name: MOORED BARGE
    length_m: 30.0
    beam_m: 8.0
    speed_mps: 0.0
    start_ll: [50.7795, -1.1975]  # constant course from a lat/lon point [lat_deg, lon_deg]
    course_deg: 90.0
    nav_status: 5                # moored: reported every 180 s
  - mmsi: 232000888
    name: PATROL
    length_m: 8.0
    beam_m: 3.0
    speed_mps: 4.0
    loop: true                   # go round the route for ever
    route_ll: [[50.7820, -1.2010], [50.7820, -1.1940], [50.7830, -1.1940], [50.7830, -1.2010]]

environment:
  seed: 11
