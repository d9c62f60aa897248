# papf-companion service configuration. Check it with `papf-companion check-config FILE`;
# run it with `papf-companion run --config FILE [--connect URL]`. docs/deploy.md explains
# every key. Units are in the key names; angles are degrees in this file. Relative paths are
# relative to this file's folder. Every section and key is optional unless noted.

connection:
  url: tcp:127.0.0.1:5760        # tcp:HOST:PORT | udpin:HOST:PORT | udpout:HOST:PORT |
                                 # /dev/ttyUSB0:57600 (--connect overrides)
  source_system: 1               # our MAVLink system id: the vehicle's (SYSID_THISMAV)
  source_component: 191          # MAV_COMP_ID_ONBOARD_COMPUTER
  heartbeat_rate_hz: 1.0         # companion HEARTBEAT rate (vehicle time)
  link_timeout_s: 3.0            # no vehicle HEARTBEAT for this long -> link lost, stop steering
  command_timeout_s: 1.0         # resend a COMMAND_LONG not acknowledged within this
  command_retries: 3             # resends before a command counts as failed

clock:
  time_scale: 1.0                # vehicle seconds per wall second: 1 on a real boat; the
                                 # simulator's --speedup when it runs faster (--time-scale)
  lockstep: false                # true only against sitl-boat --lockstep (the demo sets it)
  silence_grace_s: 5.0           # lockstep: wall s of silence before the clock runs on alone

keepup:                          # when the service counts itself behind (vehicle time)
  max_telemetry_age_s: 0.5       # a steering cycle on an older position: `behind` event
  max_target_interval_s: 1.0     # targets further apart while steering: `behind` event
                                 # (default: 1 s or 2 guidance periods, whichever is longer)
  failsafe_gap_fraction: 0.5     # a gap of this x GUID_TIMEOUT: failsafe, HOLD

telemetry:                       # rates requested with SET_MESSAGE_INTERVAL (vehicle time)
  position_rate_hz: 5.0          # GLOBAL_POSITION_INT: each report runs a guidance cycle
  attitude_rate_hz: 10.0         # ATTITUDE: heading
  vfr_hud_rate_hz: 2.0           # VFR_HUD: heading fallback
  gps_raw_rate_hz: 2.0           # GPS_RAW_INT: fix quality, position fallback
  ais: true                      # request AIS_VESSEL (the autopilot's AIS receiver)
  ais_rate_hz: 5.0               # AIS_VESSEL interval (the autopilot round-robins vessels)

guidance:
  rate_hz: 5.0                   # guidance cycles per vehicle second (1..20); keep the period
                                 # well inside the autopilot's guided timeout (Rover: 3 s)
  command: attitude              # attitude: SET_ATTITUDE_TARGET heading + thrust (speed /
                                 # WP_SPEED); velocity: SET_POSITION_TARGET_GLOBAL_INT
                                 # velocity + yaw
  engagement: wait               # wait: guide only while the operator has GUIDED + armed;
                                 # takeover: set GUIDED (and arm) by itself once the vehicle
                                 # reports itself ready (EKF, pre-arm checks)
  arm: true                      # under takeover, arm as well
  arm_attempts: 5                # refused arms (vehicle ready) before arming is the operator's
  arm_retry_s: 2.0               # wait after a refused arm (vehicle time), doubling ...
  arm_retry_max_s: 30.0          # ... up to this
  at_last_goal: hold             # hold: request HOLD at the last goal (awaited before an
                                 # --exit-when-done exit); none: just stop
  on_exit: hold                  # on SIGINT/SIGTERM while guiding: hold | none
  on_failsafe: hold              # stale data or a planner failure while guiding: hold | none
  max_estimate_age_s: 1.0        # position older than this stops the steering
  max_heading_lag_deg: 30.0      # re-anchor the heading reference beyond this lag
  keep_clear_max_s: 120.0        # planner HOLD with a vessel closing: keep clear first, at
                                 # most this long (0: hold at once)
  last_goal_keep_clear_max_s: 120.0  # last goal reached with a vessel closing: keep clear
                                 # first, at most this long, then HOLD (0: hold at once)

goals:
  source: config                 # config: the waypoints below; mission: download the
                                 # autopilot's mission (plan it in the ground station)
  acceptance_radius_m: 10.0      # default per-waypoint acceptance radius
  waypoints:                     # lat_deg/lon_deg, or x_m/y_m about the origin
    - {x_m: 0.0, y_m: 1000.0, acceptance_radius_m: 10.0}

chart:
  file: sim/islands_traffic.yaml # obstacles (and the origin, from its home:) shared with the
                                 # simulator; inline `obstacles:` use the same format
  margin_m: 3.0                  # static safety margin: outlines grown by this for planning

planner:                         # the PAPF planner (docs/planner.md); dt_s = 1 / rate_hz
  variant: papf                  # tapf | al | al_va | papf
  cruise_speed_mps: 2.0
  max_speed_mps: 2.0             # never above the autopilot's WP_SPEED (clamped anyway)
  min_speed_mps: 0.8
  turn_rate_max_degps: 20.0

logs:
  dir: ../logs                   # companion.tlog (every MAVLink frame) and events.jsonl
  tlog: true
  events: true
  estimate_every_s: 1.0          # an `estimate` event at most this often
