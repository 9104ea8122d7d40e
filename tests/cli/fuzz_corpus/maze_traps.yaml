world:
  kind: maze
  maze:
    min_u_traps: 2000000000
    max_attempts: 2000000000
