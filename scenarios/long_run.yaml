# The paper's long-term execution (DESIGN §5, §7): eight quadrotors for six simulated hours in a
# forest with 300 dynamic obstacles, full stack, with a planning time. Obstacle positions are
# logged every 10 s to keep the event log small.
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
# MH's planning time: a plan takes effect 80 ms after the instant it was begun, as on a robot whose
# planner needs time (the threads then compute the plans in flight side by side; docs/simulator.md,
# "Planning time"). 80 ms is under half the re-planning period and covers about eight times this
# machine's 99th-percentile plan (about 10 ms), the margin a slower on-board computer needs.
timing:
  mh_latency_s: 0.08
recorder:
  state_period_s: 1.0
  obstacle_period_s: 10.0
