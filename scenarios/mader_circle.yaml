# The MADER circle benchmark (Tordesillas & How, "MADER", T-RO 2021, Fig. 1(a); set-up read from
# the authors' code history, docs/results/peers.md): 32 robots on a circle of radius 10 m at z = 1 m,
# each flying to its antipodal point, all started together; 25 static 0.4 x 0.4 x 4 m pillars with
# centres U[-7, 7]^2 (the forest generator: 0.4 m pillars of the workspace's 4 m height, centres
# uniform 4.8 + 0.2 m inside the 12 m workspace edge, no spacing rule); 25 moving 0.6 m cubes on
# trefoils with t' = t/1.2 + phi, phi ~ U(-2 pi, 2 pi), centres U[-6, 6]^2, z0 = 1. MADER gives no
# timeout: 60 s here. The peer metrics as in rmader_circle.yaml; the vehicle is our Hummingbird.
# `mrnav bench mader-circle` sets the channel's fixed delay, the seed and the modules.
name: mader_circle
seed: 1
duration_s: 60
robots: 32
vehicle: hummingbird
modules: lh,mh,sh       # the full stack (the ablation switches; --modules overrides)
world:
  kind: forest
  workspace_min: [-12, -12, 0]
  workspace_max: [12, 12, 4]
  forest:
    num_pillars: 25
    min_width_m: 0.4
    max_width_m: 0.4
    min_gap_m: 0
    border_margin_m: 4.8
  dynamic:
    count: 25
    motions:
      - kind: trefoil
        share: 1
        size_m: 0.6
        time_scale_s: 1.2
        phase_range: [-6.283185307179586, 6.283185307179586]
        scale_m: 1.0
        center_min: [-6, -6, 1]
        center_max: [6, 6, 1]
channel:                # every message held exactly this long, none lost (bench sets the delay)
  drop_probability: 0
  delay_distribution: uniform
  delay_min_s: 0
  delay_max_s: 0
tasks:
  goal_tolerance_m: 0.15
benchmark:
  enabled: true
  separation_linf_m: 0.25
  goal_tolerance_m: 0.15
  stop_speed_mps: 0.01
  sample_period_s: 0.01
  stop_when_arrived: true
script:
  - {start: [10.0000, 0.0000, 1], goals: [[-10.0000, 0.0000, 1]]}
  - {start: [9.8079, 1.9509, 1], goals: [[-9.8079, -1.9509, 1]]}
  - {start: [9.2388, 3.8268, 1], goals: [[-9.2388, -3.8268, 1]]}
  - {start: [8.3147, 5.5557, 1], goals: [[-8.3147, -5.5557, 1]]}
  - {start: [7.0711, 7.0711, 1], goals: [[-7.0711, -7.0711, 1]]}
  - {start: [5.5557, 8.3147, 1], goals: [[-5.5557, -8.3147, 1]]}
  - {start: [3.8268, 9.2388, 1], goals: [[-3.8268, -9.2388, 1]]}
  - {start: [1.9509, 9.8079, 1], goals: [[-1.9509, -9.8079, 1]]}
  - {start: [0.0000, 10.0000, 1], goals: [[0.0000, -10.0000, 1]]}
  - {start: [-1.9509, 9.8079, 1], goals: [[1.9509, -9.8079, 1]]}
  - {start: [-3.8268, 9.2388, 1], goals: [[3.8268, -9.2388, 1]]}
  - {start: [-5.5557, 8.3147, 1], goals: [[5.5557, -8.3147, 1]]}
  - {start: [-7.0711, 7.0711, 1], goals: [[7.0711, -7.0711, 1]]}
  - {start: [-8.3147, 5.5557, 1], goals: [[8.3147, -5.5557, 1]]}
  - {start: [-9.2388, 3.8268, 1], goals: [[9.2388, -3.8268, 1]]}
  - {start: [-9.8079, 1.9509, 1], goals: [[9.8079, -1.9509, 1]]}
  - {start: [-10.0000, 0.0000, 1], goals: [[10.0000, 0.0000, 1]]}
  - {start: [-9.8079, -1.9509, 1], goals: [[9.8079, 1.9509, 1]]}
  - {start: [-9.2388, -3.8268, 1], goals: [[9.2388, 3.8268, 1]]}
  - {start: [-8.3147, -5.5557, 1], goals: [[8.3147, 5.5557, 1]]}
  - {start: [-7.0711, -7.0711, 1], goals: [[7.0711, 7.0711, 1]]}
  - {start: [-5.5557, -8.3147, 1], goals: [[5.5557, 8.3147, 1]]}
  - {start: [-3.8268, -9.2388, 1], goals: [[3.8268, 9.2388, 1]]}
  - {start: [-1.9509, -9.8079, 1], goals: [[1.9509, 9.8079, 1]]}
  - {start: [0.0000, -10.0000, 1], goals: [[0.0000, 10.0000, 1]]}
  - {start: [1.9509, -9.8079, 1], goals: [[-1.9509, 9.8079, 1]]}
  - {start: [3.8268, -9.2388, 1], goals: [[-3.8268, 9.2388, 1]]}
  - {start: [5.5557, -8.3147, 1], goals: [[-5.5557, 8.3147, 1]]}
  - {start: [7.0711, -7.0711, 1], goals: [[-7.0711, 7.0711, 1]]}
  - {start: [8.3147, -5.5557, 1], goals: [[-8.3147, 5.5557, 1]]}
  - {start: [9.2388, -3.8268, 1], goals: [[-9.2388, 3.8268, 1]]}
  - {start: [9.8079, -1.9509, 1], goals: [[-9.8079, 1.9509, 1]]}
