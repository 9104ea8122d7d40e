tasks:
  goal_tolerance_m: -1
  deadlock_min_s: -1e300
  deadlock_factor: .nan
