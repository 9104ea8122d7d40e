robots: 3
script:
  - start: [0, 0, 1]
