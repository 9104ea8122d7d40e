world:
  static_resolution_m: 1e-6
