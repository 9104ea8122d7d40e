robots: 2
world:
  kind: forest
  kind: maze
