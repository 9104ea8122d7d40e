world:
  dynamic:
    count: 500000
