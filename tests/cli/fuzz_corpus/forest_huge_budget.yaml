world:
  forest:
    num_pillars: 2000000000
    max_attempts: 2000000000
    min_gap_m: 0
    min_width_m: 1e-9
    max_width_m: 1e-9
