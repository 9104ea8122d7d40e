# A forest with 300 moving obstacles that move in six ways (docs/obstacle-motions.md): the paper's
# rotation about the vertical axis through the origin (90), constant velocity reflecting off the
# workspace faces and the pillars (45), loops through four random waypoints (45), MADER-style
# trefoils (30), flights to random goals (40), and interactive obstacles that hold a station and
# are pushed away by the nearest robot (50). Eight quadrotors, x, y in [-15, 15] m, z in [0, 6] m,
# 300 s. Rotation and interactive are behaviour models of the estimator's family; the other four
# are not (a robustness test of the estimator and the planner).
name: forest_mixed_motions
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
    count: 300
    min_diagonal_m: 1.2
    max_diagonal_m: 1.6
    min_speed_mps: 0.25
    max_speed_mps: 0.35
    motions:
      - {kind: rotation, share: 0.3}
      - {kind: constant_velocity, share: 0.15}
      - {kind: waypoints, share: 0.15, num_waypoints: 4}
      - {kind: trefoil, share: 0.1, time_scale_s: 5.2, scale_m: 1.0}
      - {kind: goal_seeking, share: 0.133333}
      - {kind: interactive, share: 0.166667, repulsive_strength: 1.0}   # 50 of the 300
