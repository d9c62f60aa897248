# A 40 m wide channel running north between two banks, with a buoy in its eastern lane (given
# in lat/lon, at about x 10 m, y 450 m) and a ferry coming down the western lane. Task: transit
# from the south entrance to about (0, 800). The channel is marked for the companion's rule 9
# (`channels:`). See open_water.yaml for every key and its units.

name: narrow_channel

home: {lat_deg: 54.3500, lon_deg: 10.1700, alt_m: 0.0, heading_deg: 0.0}

start: {x_m: 0.0, y_m: -50.0, heading_deg: 0.0}

obstacles:
  - name: west_bank
    polygon: [[-20.0, 0.0], [-20.0, 700.0], [-200.0, 700.0], [-200.0, 0.0]]
  - name: east_bank
    polygon: [[20.0, 0.0], [200.0, 0.0], [200.0, 700.0], [20.0, 700.0]]
  - name: channel_buoy           # a circle given in lat/lon: lat_deg, lon_deg, radius_m
    circle_ll: {lat_deg: 54.354043, lon_deg: 10.170154, radius_m: 1.5}

channels:                        # for the companion (rule 9: keep to the starboard side);
  - name: main_channel           # the simulator ignores this section
    centreline: [[0.0, 0.0], [0.0, 700.0]]
    width_m: 40.0

traffic:
  - mmsi: 211000042
    name: FERRY DOWN
    length_m: 25.0
    beam_m: 7.0
    start_time_s: 30.0
    speed_mps: 3.0
    route: [[-8.0, 900.0], [-8.0, 600.0], [-8.0, -200.0]]   # keeps to its starboard side

environment:
  current_north_mps: -0.2        # an ebb running south along the channel
  seed: 3

truth:
  near_miss_m: 3.0

task:                            # the companion's job (papf-companion demo; ignored here)
  goals:
    - {x_m: 0.0, y_m: 800.0, acceptance_radius_m: 8.0}
