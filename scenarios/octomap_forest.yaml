# forest_400 with its static world read from an OctoMap file (docs/own-world.md): worlds/forest_400_seed1.bt
# was written by `mrnav export-map scenarios/forest_400.yaml --seed 1 --out scenarios/worlds/forest_400_seed1.bt`
# (the pillars of forest_400's seed 1 at 0.2 m). The octree's occupied voxels are merged into boxes for the
# planners; the simulator collides against the same voxels. Everything else is forest_400's: with seed 1
# the dynamic obstacles, starts and goals are those of forest_400 seed 1 (other seeds keep the seed-1 forest).
name: octomap_forest
seed: 1
duration_s: 300
robots: 8
vehicle: hummingbird
modules: lh,mh,sh
world:
  kind: octomap
  octomap_file: worlds/forest_400_seed1.bt
  workspace_min: [-15, -15, 0]
  workspace_max: [15, 15, 6]
  dynamic:
    count: 400
    min_diagonal_m: 1.2
    max_diagonal_m: 1.6
    min_speed_mps: 0.25
    max_speed_mps: 0.35
