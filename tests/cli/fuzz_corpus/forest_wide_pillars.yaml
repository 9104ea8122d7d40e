world:
  forest:
    min_width_m: 40
    max_width_m: 40
