world:
  workspace_min: [-15, -15, 0]
  workspace_max: [15, 15, 0.01]
