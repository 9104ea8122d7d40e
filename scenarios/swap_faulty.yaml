# Eight robots on a circle of radius 6 m swap to the opposite points through a crowded centre,
# MH alone with ideal tracking (each robot follows its reference exactly), over a faulty channel:
# 50 % of the messages dropped, delays uniform in [0, 1] s (so re-ordered). Teammates are kept
# apart only by DSHTs (docs/dsht-protocol.md); with ideal tracking there must be no teammate
# collision whatever the channel does (issue 8). Run: mrnav run scenarios/swap_faulty.yaml --seed K
name: swap_faulty
seed: 1
duration_s: 60
robots: 8
vehicle: hummingbird
modules: mh
timing:
  ideal_tracking: true
world:
  kind: forest
  workspace_min: [-10, -10, 0]
  workspace_max: [10, 10, 4]
  forest: {num_pillars: 0}
  dynamic: {count: 0}
channel:
  drop_probability: 0.5
  delay_distribution: uniform
  delay_min_s: 0.0
  delay_max_s: 1.0
script:
  - {start: [6.0000, 0.0000, 1.5], goals: [[-6.0000, -0.0000, 1.5]]}
  - {start: [4.2426, 4.2426, 1.5], goals: [[-4.2426, -4.2426, 1.5]]}
  - {start: [0.0000, 6.0000, 1.5], goals: [[-0.0000, -6.0000, 1.5]]}
  - {start: [-4.2426, 4.2426, 1.5], goals: [[4.2426, -4.2426, 1.5]]}
  - {start: [-6.0000, 0.0000, 1.5], goals: [[6.0000, -0.0000, 1.5]]}
  - {start: [-4.2426, -4.2426, 1.5], goals: [[4.2426, 4.2426, 1.5]]}
  - {start: [-0.0000, -6.0000, 1.5], goals: [[0.0000, 6.0000, 1.5]]}
  - {start: [4.2426, -4.2426, 1.5], goals: [[-4.2426, 4.2426, 1.5]]}
