world:
  kind: maze
  maze:
    door_width_m: 50
