robots: !!str 8
duration_s: !!binary aGVsbG8=
