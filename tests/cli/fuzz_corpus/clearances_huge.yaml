placement:
  static_clearance_m: 1e300
  min_separation_m: 1e300
lh:
  goals:
    clearance_m: 1e300
  planner:
    clearance_m: 1e300
    snap_radius_m: 1e300
