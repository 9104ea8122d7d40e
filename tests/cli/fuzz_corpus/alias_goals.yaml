robots: 1
script:
  - start: [0, 0, 1]
    goals: &g [[1, 1, 1], [2, 2, 2], [3, 3, 3]]
  - start: [1, 0, 1]
    goals: *g
