{robots: 8, robots: 9}
