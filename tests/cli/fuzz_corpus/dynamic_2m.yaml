world:
  dynamic:
    count: 2000000
