timing:
  physics_step_s: 1e-9
  control_period_s: 1e-9
  