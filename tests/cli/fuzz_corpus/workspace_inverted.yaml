world:
  workspace_min: [15, 15, 6]
  workspace_max: [-15, -15, 0]
