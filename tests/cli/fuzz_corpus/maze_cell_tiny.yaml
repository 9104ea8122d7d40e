world:
  kind: maze
  maze:
    cell_size_m: 1e-300
