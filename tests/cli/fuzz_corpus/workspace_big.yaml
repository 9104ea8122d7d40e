world:
  workspace_min: [-3000, -3000, 0]
  workspace_max: [3000, 3000, 100]
