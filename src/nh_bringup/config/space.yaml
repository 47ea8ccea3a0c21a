# Parameters of the three nodes for the space system (ros__parameters layout).
# Reference gains, the same for all four systems: k = 100, sigma = 0.1, beta = 10,
# eps = 0.001 (the paper: k = 10; pass -p k:=10.0 to run with it).
# Kinematic parameters (kinematics.*) are what the controllers know; the plant's
# dynamics.* are the true model, private to the plant.
/**:
  ros__parameters:
    system: space

plant:
  ros__parameters:
    mode: lockstep
    dt: 0.002
    substeps: 4
    t_final: 60.0
    initial_state: [0.3, 0.4, 1.0471975511965976]
    effort_limit: 1000.0
    command_timeout: 0.05
    dynamics: {J: 20.0, m: 5.0, l: 1.0}

kinematic_stabilizer:
  ros__parameters:
    eps: 0.001
    singular_margin: 0.001
    kinematics: {J: 20.0, m: 5.0, l: 1.0}

adaptive_tracker:
  ros__parameters:
    law: adaptive
    k: 100.0   # reference gain (paper: 10, too slow for car and hopping; see README)
    sigma: 0.1
    beta: 10.0
    dt: 0.002
    effort_limit: 1000.0
    kinematics: {J: 20.0, m: 5.0, l: 1.0}
