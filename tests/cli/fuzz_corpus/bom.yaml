robots: 2
duration_s: 1
