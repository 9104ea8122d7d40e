world:
  kind: maze
  maze:
    cell_size_m: 0.01
