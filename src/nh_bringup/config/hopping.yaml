# Parameters of the three nodes for the hopping system (ros__parameters layout).
# The paper's gains: k = 10, sigma = 0.1, beta = 10, eps = 0.001 (Section 4, "not
# tuned"); the project's reference gain k = 100 is one -p k:=100.0 away (README,
# "The paper's gains").
# Kinematic parameters (kinematics.*) are what the controllers know; the plant's
# dynamics.* are the true model, private to the plant.
#
# Reliability (see README "Failure behaviour"): mode and QoS are shared by all
# nodes (a reliable subscription does not match a best-effort publisher).
# The age limits apply in realtime mode only (in lockstep the stamps are
# simulated time and the plant's lockstep_timeout reports a lost message):
# at 500 Hz, 0.2 s is 100 periods -- far above normal latency (~1-2 ms) and
# the 0.1-0.15 s scheduling stalls seen when the three nodes share two loaded
# cores, short enough that a robot whose controller dies coasts for at most
# ~0.2 s before efforts go to zero (diff_drive_controller's cmd_vel_timeout
# is 0.5 s). On a dedicated machine 0.05 s works.
/**:
  ros__parameters:
    system: hopping
    mode: lockstep          # lockstep | realtime (./nh graph --mode overrides it)
    qos_reliability: reliable  # reliable | best_effort, the same for every node
    time_jump: 1.0          # s: a stamp jump larger than this resets the controllers

plant:
  ros__parameters:
    dt: 0.002
    substeps: 4
    t_final: 60.0
    initial_state: [0.5, -0.5, 1.5]
    effort_limit: 1000.0
    command_timeout: 0.2    # realtime: zero effort when the last command is older (s)
    lockstep_timeout: 10.0  # lockstep: no command for a state this long (wall s) -> exit 3
    dynamics: {J: 10.0, m: 5.0}

kinematic_stabilizer:
  ros__parameters:
    eps: 0.001
    singular_margin: 0.001  # chart margin: closer to the singular set -> STATUS_SINGULAR, v_d = 0
    max_state_age: 0.2      # realtime: publish nothing from a state older than this (s)
    kinematics: {mass_ratio: 0.5}

adaptive_tracker:
  ros__parameters:
    law: adaptive
    k: 10.0    # the paper's gain
    sigma: 0.1
    beta: 10.0
    dt: 0.002
    effort_limit: 1000.0
    anti_windup: true       # freeze f, A, B while efforts saturate
    max_input_age: 0.2      # realtime: zero effort when state/v_d is older than this (s)
    stale_check_rate: 100.0 # Hz
    kinematics: {mass_ratio: 0.5}
