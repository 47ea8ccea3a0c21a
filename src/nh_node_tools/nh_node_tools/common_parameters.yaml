# Parameter entries shared by several nodes, included by name from a node's schema
# (`include: [graph_node]`). Format: nh_node_tools/schema.py.
# Read-only (read at start-up) unless said otherwise.

graph_node:  # every node of the control graph: plant, kinematic_stabilizer, adaptive_tracker
  system:
    type: string
    default_value: two_wheel
    description: the robot (the paper's four systems)
    validation:
      one_of<>: [[two_wheel, car, hopping, space]]
  mode:
    type: string
    default_value: lockstep
    description: >
      lockstep or realtime (see Time modes); the controllers' age checks run in realtime only
    validation:
      one_of<>: [[lockstep, realtime]]
  qos_reliability:
    type: string
    default_value: reliable
    description: reliability of the graph topics (every node must agree)
    validation:
      one_of<>: [[reliable, best_effort]]
  qos_depth:
    type: int
    default_value: 100
    description: keep-last depth of the graph topics
    validation:
      bounds<>: [1, 10000]
  thread_priority:
    type: int
    default_value: 0
    description: >
      realtime only: 1..99 runs every thread of the node (DDS receive threads too) under
      SCHED_FIFO at that priority, as ros2_control's control node; 0 = normal scheduling.
      Needs CAP_SYS_NICE or an rtprio limit, else a warning
    validation:
      bounds<>: [0, 99]
  cpu_affinity:
    type: int_array
    default_value: [-1]
    description: >
      CPUs every thread of the node may run on ([-1] = any, ros2_control's convention);
      a CPU this machine does not have is refused
    validation:
      cpu_list<>: []
  summary_file:
    type: string
    default_value: ""
    description: JSON summary written at shutdown ("" = none; written atomically)
  expected_publishers:
    type: int
    default_value: 1
    description: >
      publishers expected on each subscribed input topic (DDS matched publications, checked
      twice a second); more are logged, counted and listed in the summary (0 = no check)
    validation:
      bounds<>: [0, 1000]
  extra_publisher_policy:
    type: string
    default_value: warn
    description: >
      while an input has more publishers than expected - warn (keep using it) or refuse
      (plant - zero effort, lockstep - stop with exit 3; stabilizer - publish nothing;
      tracker - zero effort)
    validation:
      one_of<>: [[warn, refuse]]

controller:  # the kinematic stabilizer and the adaptive tracker
  time_jump:
    type: double
    default_value: 1.0
    description: >
      a stamp jump larger than this (s) restarts the stabilizer's time origin / resets the
      tracker's f, A, B
    validation:
      bounds<>: [0.0, 3600.0]
      gt<>: [0.0]
  time_jump_confirm:
    type: double
    default_value: 0.5
    description: >
      a stamp jump is accepted only after no state on the current time base has arrived for
      this long (wall s); until then the new stamps are rejected (time_jump_unconfirmed), so
      fake stamps among live ones never reset the controllers
    validation:
      bounds<>: [0.0, 3600.0]
  max_clock_offset:
    type: double
    default_value: 0.5
    description: >
      realtime: a state (tracker - also v_d) stamp further than this from the local clock,
      either way, is rejected before pairing (stamp_off_clock; s; 0 = off)
    validation:
      bounds<>: [0.0, 3600.0]
  state_envelope:  # plausibility, not a safety limit: keeps absurd finite values from the math
    position:
      type: double_array
      per_system:
        two_wheel: [1000.0, 1000.0, 10000.0]
        car: [1000.0, 1000.0, 10000.0, 10000.0]
        hopping: [10000.0, 10000.0, 1000.0]
        space: [10000.0, 10000.0, 10000.0]
      description: >
        max abs of each configuration coordinate (m, rad; headings unwrapped) a state may
        have; beyond it the state is rejected (outside_envelope)
      validation:
        size_of_default<>: []
        element_bounds<>: [1.0e-6, 1.0e12]
    velocity:
      type: double_array
      per_system:
        two_wheel: [1000.0, 1000.0]
        car: [1000.0, 1000.0]
        hopping: [1000.0, 1000.0]
        space: [1000.0, 1000.0]
      description: >
        max abs of each reduced velocity (m/s, rad/s) a state (tracker - also v_d) may
        have; beyond it the message is rejected (outside_envelope)
      validation:
        size_of_default<>: []
        element_bounds<>: [1.0e-6, 1.0e12]
  kinematics:  # what the controllers know of the robot (nh_kinematics.make_system)
    p1:
      type: double
      per_system: {two_wheel: 1.0}
      description: two-wheel actuator constant p1 (wheel radius / axle geometry)
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    p2:
      type: double
      per_system: {two_wheel: 1.0}
      description: two-wheel actuator constant p2
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    l:
      type: double
      per_system: {car: 0.5, space: 1.0}
      description: car wheel base / space robot link length (m)
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    mass_ratio:
      type: double
      per_system: {hopping: 0.5}
      description: hopping robot leg mass over body inertia, m/J
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    J:
      type: double
      per_system: {space: 20.0}
      description: space robot vehicle inertia (only ratios enter the momentum map)
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    m:
      type: double
      per_system: {space: 5.0}
      description: space robot link point mass (only ratios enter the momentum map)
      validation:
        bounds<>: [1.0e-6, 1.0e6]

compiled_core:  # the nodes whose one-state core has a compiled twin: plant, kinematic_stabilizer
  core:
    type: string
    default_value: python
    description: >
      python - the pure numpy/math core; compiled - the same one-state code compiled by
      numba (an optional dependency; outputs equal to rounding, a third to a fifth of the
      CPU per call; compiled at start-up or loaded from the disk cache $NH_CACHE_DIR)
    validation:
      one_of<>: [[python, compiled]]
