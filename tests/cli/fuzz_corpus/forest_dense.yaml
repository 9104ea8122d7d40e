world:
  forest:
    num_pillars: 100000
