# Trefoil obstacles as in the MADER/RMADER benchmarks (docs/obstacle-motions.md): 0.4 m cubes on
# x = sin t' + 2 sin 2t' + x0, y = cos t' - 2 cos 2t' + y0, z = -sin 3t' + z0, t' = t/5.2 + phi,
# phi ~ U(-2 pi, 2 pi), centres (x0, y0) ~ U[-5.5, 5.5]^2, z0 = 1. 100 of them in the middle of the
# paper's forest; eight quadrotors, x, y in [-15, 15] m, z in [0, 6] m, 300 s.
name: forest_trefoil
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
    count: 100
    motions:
      - kind: trefoil
        share: 1
        size_m: 0.4
        time_scale_s: 5.2
        phase_range: [-6.283185307179586, 6.283185307179586]
        scale_m: 1.0
        center_min: [-5.5, -5.5, 1]
        center_max: [5.5, 5.5, 1]
