robot:
  state_report_period_s: 1e-300
  task_done_resend_s: 1e-300
  mh:
    replan_period_s: 1e-300
