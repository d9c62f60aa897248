# Channels and harbour entrances with traffic, for a small USV (own ship 2 m/s, distances in
# metres, local ENU about home: x east, y north).
#
# The channel is 60 m wide (banks at x = +-30 m) and runs north from y = 0 to 700 m; the harbour
# has two breakwater arms at y = 400-420 m with a 50 m entrance between x = -25 and 25 m. The
# channel and a 50 m fairway through the entrance (y = -60 to 520 m) are marked as `channels:`
# (rule 9: the companion keeps to the starboard side of the centreline; docs/planner.md), and
# the suite's table gives the share of the time in them on the starboard side. The channel-ferry
# runs are config/sim/narrow_channel.yaml (a 40 m channel, a buoy in our lane, a 25 x 7 m ferry
# coming down the other lane) with three seeds. Traffic follows scripted routes and does not
# give way. Times: the own ship is under way at 2 m/s from t ~ 7.2 s (see imazu.yaml), so a
# vessel released at 7.2 s meets the nominal track where stated.
# Run: papf-companion suite run config/suites/narrow.yaml --out out/narrow

name: narrow
description: A 60 m channel and a 50 m harbour entrance, with a vessel met head-on, overtaken,
  overtaking and crossing.
service_config: ../service.yaml
max_sim_s: 900

defaults:
  home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
  sensors: {gps_lock_time_s: 1.0}
  params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
  environment: {seed: 21}
  truth: {rate_hz: 2.0}

scoring:
  near_miss_m: 3.0                 # hull to hull; tighter than in open water, as in a channel
  colregs:
    risk_cpa_m: 40.0
    early_range_m: 80.0
    stand_on_release_m: 50.0
    overtake_clear_m: 6.0

scenarios:
  - name: channel-head-on
    situation: head-on, mid-channel
    scenario:
      start: {x_m: 0.0, y_m: -40.0, heading_deg: 0.0}
      obstacles: &channel
        - {name: west_bank, polygon: [[-30, 0], [-30, 700], [-200, 700], [-200, 0]]}
        - {name: east_bank, polygon: [[30, 0], [200, 0], [200, 700], [30, 700]]}
      channels: &fairway
        - {name: fairway, centreline: [[0, 0], [0, 700]], width_m: 60.0}
      traffic:               # meets the nominal track at y = 360 m, 200 s after 7.2 s
        - {mmsi: 235400001, name: DOWN CHANNEL, length_m: 10.0, beam_m: 3.5, speed_mps: 2.0,
           start_time_s: 7.2, route: [[0.0, 760.0], [0.0, -300.0]]}
      task: {goals: [{x_m: 0.0, y_m: 760.0, acceptance_radius_m: 8.0}]}

  - name: channel-overtaking
    situation: overtaking a slower vessel in the channel
    scenario:
      start: {x_m: 0.0, y_m: -40.0, heading_deg: 0.0}
      obstacles: *channel
      channels: *fairway
      traffic:               # we come up on it at y ~ 240 m
        - {mmsi: 235400002, name: SLOW AHEAD, length_m: 8.0, beam_m: 3.0, speed_mps: 1.0,
           start_time_s: 7.2, route: [[3.0, 100.0], [3.0, 1000.0]]}
      task: {goals: [{x_m: 0.0, y_m: 760.0, acceptance_radius_m: 8.0}]}

  - name: channel-overtaken
    situation: overtaken in the channel by a faster vessel
    scenario:
      start: {x_m: 0.0, y_m: -40.0, heading_deg: 0.0}
      obstacles: *channel
      channels: *fairway
      traffic:               # catches the nominal track from astern at y ~ 380 m
        - {mmsi: 235400003, name: FAST ASTERN, length_m: 10.0, beam_m: 3.5, speed_mps: 3.0,
           start_time_s: 7.2, route: [[0.0, -250.0], [0.0, 1000.0]]}
      task: {goals: [{x_m: 0.0, y_m: 760.0, acceptance_radius_m: 8.0}]}

  - name: harbour-outbound
    situation: head-on in a harbour entrance
    scenario:
      start: {x_m: 0.0, y_m: -40.0, heading_deg: 0.0}
      obstacles: &harbour
        - {name: west_breakwater, polygon: [[-25, 400], [-25, 420], [-250, 420], [-250, 400]]}
        - {name: east_breakwater, polygon: [[25, 400], [250, 400], [250, 420], [25, 420]]}
      channels: &entrance    # the fairway through the entrance
        - {name: entrance, centreline: [[0, -60], [0, 520]], width_m: 50.0}
      traffic:               # leaves through the entrance as we arrive (both at y ~ 410 m)
        - {mmsi: 235400004, name: OUTBOUND, length_m: 12.0, beam_m: 4.0, speed_mps: 1.5,
           start_time_s: 105.5, route: [[0.0, 600.0], [0.0, 250.0], [120.0, -100.0]]}
      task: {goals: [{x_m: 0.0, y_m: 560.0, acceptance_radius_m: 8.0}]}

  - name: harbour-approach-crossing
    situation: crossing from starboard off a harbour entrance
    scenario:
      start: {x_m: 0.0, y_m: -40.0, heading_deg: 0.0}
      obstacles: *harbour
      channels: *entrance
      traffic:               # crosses the approach at y = 250 m, CPA 0 m 145 s after 7.2 s
        - {mmsi: 235400005, name: ACROSS, length_m: 12.0, beam_m: 4.0, speed_mps: 2.0,
           start_time_s: 7.2, route: [[290.0, 250.0], [-400.0, 250.0]]}
      task: {goals: [{x_m: 0.0, y_m: 560.0, acceptance_radius_m: 8.0}]}

  - name: harbour-inbound-overtaking
    situation: overtaking a slower vessel through a harbour entrance
    scenario:
      start: {x_m: 0.0, y_m: -40.0, heading_deg: 0.0}
      obstacles: *harbour
      channels: *entrance
      traffic:               # we would come up on it in the entrance (y ~ 390 m); inside
                             # the harbour it turns west to its berth
        - {mmsi: 235400006, name: SLOW INBOUND, length_m: 8.0, beam_m: 3.0, speed_mps: 1.0,
           start_time_s: 7.2, route: [[4.0, 175.0], [4.0, 470.0], [-300.0, 470.0]]}
      task: {goals: [{x_m: 0.0, y_m: 560.0, acceptance_radius_m: 8.0}]}

  - name: channel-ferry-s3
    situation: head-on with a ferry in a 40 m channel, a buoy in our lane
    scenario: &ferry
      start: {x_m: 0.0, y_m: -50.0, heading_deg: 0.0}
      obstacles:
        - {name: west_bank, polygon: [[-20, 0], [-20, 700], [-200, 700], [-200, 0]]}
        - {name: east_bank, polygon: [[20, 0], [200, 0], [200, 700], [20, 700]]}
        - {name: channel_buoy, circle: {x_m: 10.0, y_m: 450.0, radius_m: 1.5}}
      channels:
        - {name: main_channel, centreline: [[0, 0], [0, 700]], width_m: 40.0}
      traffic:
        - {mmsi: 211000042, name: FERRY DOWN, length_m: 25.0, beam_m: 7.0, speed_mps: 3.0,
           start_time_s: 30.0, route: [[-8.0, 900.0], [-8.0, 600.0], [-8.0, -200.0]]}
      environment: {current_north_mps: -0.2, seed: 3}
      task: {goals: [{x_m: 0.0, y_m: 800.0, acceptance_radius_m: 8.0}]}

  - name: channel-ferry-s4
    situation: the same with another seed
    scenario:
      <<: *ferry
      environment: {current_north_mps: -0.2, seed: 4}

  - name: channel-ferry-s5
    situation: the same with another seed
    scenario:
      <<: *ferry
      environment: {current_north_mps: -0.2, seed: 5}
