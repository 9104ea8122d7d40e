duration_s: 1e300
robot:
  state_report_period_s: 1e300
  mh:
    replan_period_s: 1e300
    lookahead_s: 1e300
recorder:
  state_period_s: 1e300
