robot:
  sh:
    gamma: 1e300
    safety_margin_m: 1e300
    max_static_boxes: 2147483647
    qp_max_iterations: 2147483647
