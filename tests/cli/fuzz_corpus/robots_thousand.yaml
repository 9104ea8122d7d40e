robots: 1000
modules: sh
