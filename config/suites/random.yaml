# Seeded multi-vessel fields with islands, for a small USV (own ship 2 m/s north from (0, 0) to
# (0, 700); distances in metres). Each run draws 1-4 vessels at random courses and speeds, each
# placed so its straight-line CPA to the own ship's nominal track is 0-30 m at 80-250 s after
# the own ship is under way (7.2 s, see imazu.yaml), and 0-3 round islands near the track.
# The same seed gives the same runs; change `seed` or `runs` for another sample.
# Run: papf-companion suite run config/suites/random.yaml --out out/random

name: random
description: Seeded fields of 1-4 vessels (CPA 0-30 m) and 0-3 islands.
service_config: ../service.yaml
max_sim_s: 900

defaults:
  home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}
  sensors: {gps_lock_time_s: 1.0}
  params: {SIM_EKF_SETTLE_S: 1.0, WP_SPEED: 2.0}
  truth: {rate_hz: 2.0}

scoring:
  near_miss_m: 5.0
  colregs: {risk_cpa_m: 50.0, early_range_m: 100.0}

generators:
  - random_traffic:
      prefix: random
      runs: 16
      seed: 2026
      own: {start_xy_m: [0.0, 0.0], course_deg: 0.0, speed_mps: 2.0, under_way_s: 7.2}
      goal_range_m: 700.0
      acceptance_radius_m: 10.0
      vessels: {count: [1, 4], speed_mps: [0.8, 3.0], cpa_m: [0.0, 30.0], tcpa_s: [80.0, 250.0],
                length_m: [6.0, 20.0], min_start_range_m: 150.0}
      islands: {count: [0, 3], radius_m: [15.0, 40.0], clear_of_ends_m: 80.0, lateral_m: 60.0}
