# The paper's long-term execution (DESIGN §5, §7): eight quadrotors for six simulated hours in a
# forest with 300 dynamic obstacles, full stack. Obstacle positions are logged every 10 s to keep the
# event log small.
name: long_run
seed: 1
duration_s: 21600
robots: 8
vehicle: hummingbird
modules: lh,mh,sh       # the full stack (the ablation switches; --modules overrides)
world:
  kind: forest
  workspace_min: [-15, -15, 0]
  workspace_max: [15, 15, 6]
  dynamic:
    count: 300
recorder:
  state_period_s: 1.0
  obstacle_period_s: 10.0
