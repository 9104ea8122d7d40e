world:
  dynamic:
    count: 20
    min_speed_mps: 1e300
    max_speed_mps: 1e300
    min_diagonal_m: 1e-300
    max_diagonal_m: 1e-300
