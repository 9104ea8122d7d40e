world:
  workspace_min: [.nan, 0, 0]
