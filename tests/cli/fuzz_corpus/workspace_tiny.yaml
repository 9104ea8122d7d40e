robots: 1
world:
  workspace_min: [0, 0, 0]
  workspace_max: [0.6, 0.6, 0.4]
  forest: {num_pillars: 0}
