modules: none
robots: 64
world: {dynamic: {count: 5000}}
