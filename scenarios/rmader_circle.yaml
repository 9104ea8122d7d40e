# The RMADER circle benchmark (Kondo et al., "Robust MADER", RA-L 2023; set-up read from the
# authors' run scripts, docs/results/peers.md): 10 robots evenly on a circle of radius 10 m at
# z = 1 m, each flying to its antipodal point, started 0.25 s apart (robot i at 0.25 i s; it hovers
# at its start until then); 10 moving 0.4 m cubes on trefoils, x = sin t' + 2 sin 2t' + x0,
# y = cos t' - 2 cos 2t' + y0, z = -sin 3t' + z0, t' = t/5.2 + phi, phi ~ U(-2 pi, 2 pi),
# (x0, y0) ~ U[-5.5, 5.5]^2, z0 = 1; 40 s timeout. The metrics of their plotting scripts are kept
# (benchmark.*: L-inf centre separation 0.25 m, goal within 0.15 m, stops below 0.01 m/s) and the
# run ends when every robot is at its goal. The vehicle is our Hummingbird with its own limits.
# `mrnav bench rmader-circle` sets the channel's fixed delay (0-300 ms), the seed and the modules.
name: rmader_circle
seed: 1
duration_s: 40
robots: 10
vehicle: hummingbird
modules: lh,mh,sh       # the full stack (the ablation switches; --modules overrides)
world:
  kind: forest
  workspace_min: [-12, -12, 0]
  workspace_max: [12, 12, 4]
  forest: {num_pillars: 0}
  dynamic:
    count: 10
    motions:
      - kind: trefoil
        share: 1
        size_m: 0.4
        time_scale_s: 5.2
        phase_range: [-6.283185307179586, 6.283185307179586]
        scale_m: 1.0
        center_min: [-5.5, -5.5, 1]
        center_max: [5.5, 5.5, 1]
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
  - {start: [8.0902, 5.8779, 1], goals: [[-8.0902, -5.8779, 1]], start_s: 0.25}
  - {start: [3.0902, 9.5106, 1], goals: [[-3.0902, -9.5106, 1]], start_s: 0.5}
  - {start: [-3.0902, 9.5106, 1], goals: [[3.0902, -9.5106, 1]], start_s: 0.75}
  - {start: [-8.0902, 5.8779, 1], goals: [[8.0902, -5.8779, 1]], start_s: 1}
  - {start: [-10.0000, 0.0000, 1], goals: [[10.0000, 0.0000, 1]], start_s: 1.25}
  - {start: [-8.0902, -5.8779, 1], goals: [[8.0902, 5.8779, 1]], start_s: 1.5}
  - {start: [-3.0902, -9.5106, 1], goals: [[3.0902, 9.5106, 1]], start_s: 1.75}
  - {start: [3.0902, -9.5106, 1], goals: [[-3.0902, 9.5106, 1]], start_s: 2}
  - {start: [8.0902, -5.8779, 1], goals: [[-8.0902, 5.8779, 1]], start_s: 2.25}
