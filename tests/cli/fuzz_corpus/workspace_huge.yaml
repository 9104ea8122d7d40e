world:
  workspace_min: [-1e300, -1e300, 0]
  workspace_max: [1e300, 1e300, 6]
