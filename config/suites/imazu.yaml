# The 22 Imazu encounter situations (Imazu 1987), scaled to a small USV.
#
# Geometry source: the target courses and the slow overtaken targets of the 22 situations as
# tabulated by Sawada et al. (2021, J. Marine Science and Technology, "Automatic ship collision
# avoidance using deep reinforcement learning with LSTM in continuous action spaces"), the same
# set the NTNU colav-simulator and Woerner's COLREGs evaluation use: the own ship heads north
# (000) and every target is on a collision course, all meeting it at one point at the same time.
# Cases 1-4 one target, 5-12 two, 13-22 three.
#
# Scaling: own speed 2.0 m/s (the boat's WP_SPEED); targets 2.0 m/s, overtaken targets 1.0 m/s;
# distance unit the metre; every target is placed so its CPA to the own ship's nominal track is
# 0 m (centre on centre) at TCPA 150 s after the own ship is under way, i.e. 300 m ahead of the
# start (the original's 6 NM initial range becomes 300 m of own travel; crossing targets start
# 300-600 m away). The goal is 300 m past the meeting point (600 m from the start).
# under_way_s 7.2: with the fast boot below the service has the boat at 2 m/s on y = 2 (t - 7.2),
# measured from a truth log in open water (papf-companion demo on an empty scenario).
#
# Hulls: own 2.0 x 0.8 m (sitl-boat's default boat); targets 8 x 3 m.
# Run: papf-companion suite run config/suites/imazu.yaml --out out/imazu

name: imazu
description: The 22 Imazu situations, own ship 2 m/s north, every target on a collision course
  (CPA 0 m at TCPA 150 s).
service_config: ../service.yaml
max_sim_s: 700

defaults:                          # sitl-boat scenario keys every run starts from
  home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
  sensors: {gps_lock_time_s: 1.0}
  params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
  environment: {seed: 11}
  truth: {rate_hz: 2.0}

scoring:
  near_miss_m: 5.0                 # hull to hull; 0 m (touching) is a collision
  colregs:
    risk_cpa_m: 50.0               # an encounter: straight-line CPA (centres) within this ...
    risk_tcpa_s: 300.0             # ... within this time
    head_on_bearing_deg: 10.0      # rule 14: within this of dead ahead, course within
    head_on_course_deg: 15.0       #   this of our reciprocal
    abaft_beam_deg: 22.5           # rule 13
    action_course_deg: 10.0        # a heading change of this is an action
    action_speed_fraction: 0.25    # so is a speed drop by this fraction
    substantial_course_deg: 20.0   # rule 16: substantial
    early_range_m: 100.0           # rule 16: early = first action at least this far (centres)
    early_reaction_s: 10.0         #   or this soon after an encounter that begins inside it
    stand_on_course_deg: 10.0      # rule 17: kept course within this
    stand_on_speed_mps: 0.4        #   and speed within this
    stand_on_release_m: 60.0       #   until the range is down to this
    overtake_clear_m: 10.0         # rule 13: the overtaking boat keeps this clear (hulls)

generators:
  - encounters:
      own: {start_xy_m: [0.0, 0.0], course_deg: 0.0, speed_mps: 2.0, under_way_s: 7.2}
      tcpa_s: 150.0
      goal_beyond_m: 300.0
      acceptance_radius_m: 10.0
      vessel: {length_m: 8.0, beam_m: 3.0}
      mmsi_base: 235200000
      cases:
        - {name: imazu-01, situation: head-on, targets: [{course_deg: 180}]}
        - {name: imazu-02, situation: crossing from starboard, targets: [{course_deg: 270}]}
        - {name: imazu-03, situation: overtaking, targets: [{course_deg: 0, speed_mps: 1.0}]}
        - {name: imazu-04, situation: crossing from port, targets: [{course_deg: 45}]}
        - {name: imazu-05, situation: head-on + crossing from starboard,
           targets: [{course_deg: 180}, {course_deg: 270}]}
        - {name: imazu-06, situation: two crossing from starboard,
           targets: [{course_deg: 350}, {course_deg: 315}]}
        - {name: imazu-07, situation: overtaking + crossing from starboard,
           targets: [{course_deg: 0, speed_mps: 1.0}, {course_deg: 315}]}
        - {name: imazu-08, situation: head-on + crossing from starboard,
           targets: [{course_deg: 180}, {course_deg: 270}]}
        - {name: imazu-09, situation: two crossing from starboard,
           targets: [{course_deg: 330}, {course_deg: 270}]}
        - {name: imazu-10, situation: crossing from starboard + from port,
           targets: [{course_deg: 270}, {course_deg: 15}]}
        - {name: imazu-11, situation: crossing from port + from starboard,
           targets: [{course_deg: 90}, {course_deg: 330}]}
        - {name: imazu-12, situation: two crossing from starboard,
           targets: [{course_deg: 315}, {course_deg: 350}]}
        - {name: imazu-13, situation: head-on + two crossing from port,
           targets: [{course_deg: 180}, {course_deg: 10}, {course_deg: 45}]}
        - {name: imazu-14, situation: three crossing from starboard,
           targets: [{course_deg: 350}, {course_deg: 315}, {course_deg: 270}]}
        - {name: imazu-15, situation: overtaking + two crossing from starboard,
           targets: [{course_deg: 0, speed_mps: 1.0}, {course_deg: 315}, {course_deg: 270}]}
        - {name: imazu-16, situation: crossing from port x2 + from starboard,
           targets: [{course_deg: 45}, {course_deg: 90}, {course_deg: 270}]}
        - {name: imazu-17, situation: overtaking + crossing from port + from starboard,
           targets: [{course_deg: 0, speed_mps: 1.0}, {course_deg: 10}, {course_deg: 315}]}
        - {name: imazu-18, situation: three crossing from starboard,
           targets: [{course_deg: 225}, {course_deg: 345}, {course_deg: 330}]}
        - {name: imazu-19, situation: crossing from port + two from starboard,
           targets: [{course_deg: 15}, {course_deg: 345}, {course_deg: 225}]}
        - {name: imazu-20, situation: overtaking + two crossing from starboard,
           targets: [{course_deg: 0, speed_mps: 1.0}, {course_deg: 345}, {course_deg: 270}]}
        - {name: imazu-21, situation: crossing from starboard + from port + from starboard,
           targets: [{course_deg: 345}, {course_deg: 15}, {course_deg: 270}]}
        - {name: imazu-22, situation: overtaking + two crossing from starboard,
           targets: [{course_deg: 0, speed_mps: 1.0}, {course_deg: 315}, {course_deg: 270}]}
