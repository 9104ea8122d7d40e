world: {dynamic: {count: 400}}
recorder:
  state_period_s: 0.001
  obstacle_period_s: 0.001
