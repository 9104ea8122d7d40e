robots: 2
script:
  - start: [0, 0, 1]
  - start: [0.1, 0, 1]
