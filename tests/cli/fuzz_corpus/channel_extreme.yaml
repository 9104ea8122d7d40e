channel:
  drop_probability: 1
  delay_distribution: exponential
  delay_min_s: 1e6
  delay_max_s: .inf
  delay_mean_s: 1e6
  outages:
    - {start_s: 0, end_s: .inf, from: 2147483647, to: -1}
