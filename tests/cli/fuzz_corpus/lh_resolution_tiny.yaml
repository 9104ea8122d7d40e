lh:
  planner:
    resolution_m: 1e-6
