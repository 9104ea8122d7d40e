world:
  kind: maze
  maze:
    wall_thickness_m: 3
