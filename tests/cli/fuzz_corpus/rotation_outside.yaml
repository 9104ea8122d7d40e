world:
  dynamic:
    count: 10
    rotation_center_xy: [1e6, -1e6]
    keep_inside_workspace: false
