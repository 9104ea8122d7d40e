timing: &t {physics_step_s: 0.001}
recorder: *t
