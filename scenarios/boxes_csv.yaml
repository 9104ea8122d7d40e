# A world of the user's own boxes read from a CSV file (docs/own-world.md): a small warehouse
# (scenarios/worlds/warehouse.csv: twelve racks, six columns, a conveyor bridge, pallets) in the
# paper's workspace, eight quadrotors, 100 dynamic obstacles rotating about the origin (they are
# kinematic and pass through the racks), 300 s. Inline boxes (world.boxes) add to the file's.
name: boxes_csv
seed: 1
duration_s: 300
robots: 8
vehicle: hummingbird
modules: lh,mh,sh
world:
  kind: boxes
  workspace_min: [-15, -15, 0]
  workspace_max: [15, 15, 6]
  boxes_file: worlds/warehouse.csv
  boxes:
    - {min: [-14, -1, 0], max: [-13, 1, 2]}   # a charging station by the west wall
  dynamic:
    count: 100
    min_diagonal_m: 1.2
    max_diagonal_m: 1.6
    min_speed_mps: 0.25
    max_speed_mps: 0.35
