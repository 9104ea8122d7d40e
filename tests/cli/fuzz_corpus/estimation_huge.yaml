world: {dynamic: {count: 400}}
robot:
  estimation:
    max_samples: 2147483647
    window_s: 1e300
