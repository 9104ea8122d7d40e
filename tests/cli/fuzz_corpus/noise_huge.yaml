world: {dynamic: {count: 50}}
sensing:
  range_m: 1e300
  position_noise_std_m: 1e300
  velocity_noise_std_mps: 1e300
