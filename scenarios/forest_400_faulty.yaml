# forest_400 with a faulty channel for every message (LH's and the robots' plan broadcasts): 50 %
# dropped, delays uniform in [0, 1] s (hence re-ordered). Issue 8's full-stack check.
# The paper's ablation environment "forest_400" (DESIGN §5): eight quadrotors, forest world over
# x, y in [-15, 15] m, z in [0, 6] m, 400 dynamic obstacles rotating about the vertical axis through
# the origin at a speed drawn once from [0.25, 0.35] m/s, box diagonals from [1.2, 1.6] m; 300 s.
# The module switches are usually given on the command line (--modules, or mrnav ablation).
name: forest_400_faulty
seed: 1
duration_s: 300
robots: 8
vehicle: hummingbird
modules: lh,mh,sh       # the full stack (the ablation switches; --modules overrides)
world:
  kind: forest
  workspace_min: [-15, -15, 0]
  workspace_max: [15, 15, 6]
  dynamic:
    count: 400
    min_diagonal_m: 1.2
    max_diagonal_m: 1.6
    min_speed_mps: 0.25
    max_speed_mps: 0.35
channel:
  drop_probability: 0.5
  delay_distribution: uniform
  delay_min_s: 0.0
  delay_max_s: 1.0
