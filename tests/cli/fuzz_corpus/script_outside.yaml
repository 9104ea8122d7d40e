robots: 1
script:
  - start: [100, 100, 100]
    goals: [[0, 0, -5]]
