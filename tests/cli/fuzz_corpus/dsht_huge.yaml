robot:
  dsht:
    rate_hz: 1e300
    max_windows: 2147483647
    max_held_per_teammate: 2147483647
    plan_history: 2147483647
