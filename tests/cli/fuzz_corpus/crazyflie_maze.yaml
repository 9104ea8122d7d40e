vehicle: crazyflie2
world:
  kind: maze
  maze:
    door_width_m: 0.5
    cell_size_m: 1.5
