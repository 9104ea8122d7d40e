robot:
  mh:
    max_expansions: 2147483647
    dynamic_max_expansions: 2147483647
    dynamic_escape_max_expansions: 2147483647
    max_pieces: 2147483647
    degree: 12
lh:
  planner:
    max_expansions: 2147483647
  goals:
    max_attempts: 2147483647
  max_goal_attempts: 2147483647
placement:
  max_attempts: 2147483647
