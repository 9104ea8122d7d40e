robots: 1
world: {forest: {num_pillars: 1, min_width_m: 20, max_width_m: 20, border_margin_m: 0}}
script:
  - start: [0, 0, 1]
