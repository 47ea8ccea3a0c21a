# Parameters of the plant node (nh_plant/plant_node.py): the only place their names,
# types, defaults and checks are written. Format: nh_node_tools/schema.py
# (generate_parameter_library style; per_system = a default per system). Every
# parameter is read at start-up only (read_only).
include: [graph_node, compiled_core]

plant:
  initial_state:
    type: double_array
    per_system:
      two_wheel: [1.0, 1.0, 0.5]
      car: [1.0, 0.5, 0.3, 0.0]
      hopping: [0.5, -0.5, 1.5]
      space: [0.3, 0.4, 1.0471975511965976]  # (0.3, 0.4, 60 deg)
    description: configuration x0 (coordinates as in "What each system publishes")
    validation:
      size_of_default<>: []
      element_bounds<>: [-1000.0, 1000.0]
  dt:
    type: double
    default_value: 0.002
    description: control period (s)
    validation:
      bounds<>: [0.0, 1.0]
      gt<>: [0.0]
  substeps:
    type: int
    default_value: 4
    description: RK4 sub-steps per period (zero-order hold)
    validation:
      bounds<>: [1, 1000]
  t_final:
    type: double
    default_value: 60.0
    description: simulated seconds (0 = forever)
    validation:
      bounds<>: [0.0, 1.0e6]
  effort_limit:
    type: double
    default_value: 1000.0
    description: actuator limit (symmetric)
    validation:
      bounds<>: [0.0, 1.0e9]
      gt<>: [0.0]
  command_limit_policy:
    type: string
    default_value: clip
    description: >
      a command with an entry beyond effort_limit - clip (applied saturated, as
      ros2_control's saturation limiter) or reject (not applied, as an invalid command);
      either way counted (out_of_limit_commands) and logged, at most once a second
    validation:
      one_of<>: [[clip, reject]]
  command_timeout:
    type: double
    default_value: 0.2
    description: "realtime: zero effort when the latest command is older (s)"
    validation:
      bounds<>: [0.0, 3600.0]
      gt<>: [0.0]
  lockstep_timeout:
    type: double
    default_value: 10.0
    description: "lockstep: stop with an error (exit 3) when a command does not arrive (wall s)"
    validation:
      bounds<>: [0.0, 86400.0]
      gt<>: [0.0]
  expected_subscribers:
    type: int
    default_value: 2
    description: start once this many nodes subscribe to the state topics (the graph runner sets it)
    validation:
      bounds<>: [0, 1000]
  expected_clock_subscribers:
    type: int
    default_value: 0
    description: "lockstep: also wait for this many /clock subscribers (the graph runner sets 1 when it records)"
    validation:
      bounds<>: [0, 1000]
  startup_delay:
    type: double
    default_value: 0.5
    description: wait this long (wall s) after the graph is connected before the first step
    validation:
      bounds<>: [0.0, 3600.0]
  stats_window:
    type: double
    default_value: 60.0
    description: latency and deadline statistics per window of this many wall seconds
    validation:
      bounds<>: [0.0, 86400.0]
      gt<>: [0.0]
  disturbance_bias:
    type: double
    default_value: 0.0
    description: two-wheel world-frame force disturbance, bias (seeded by seed)
    validation:
      bounds<>: [0.0, 1.0e6]
  disturbance_std:
    type: double
    default_value: 0.0
    description: two-wheel world-frame force disturbance, standard deviation
    validation:
      bounds<>: [0.0, 1.0e6]
  seed:
    type: int
    default_value: 0
    description: seed of the disturbance (and of the statistics' reservoir sampling)
    validation:
      bounds<>: [0, 2147483647]
  drop_probability:
    type: double
    default_value: 0.0
    description: "test only: drop each outgoing state message with this probability"
    validation:
      bounds<>: [0.0, 1.0]
      lt<>: [1.0]
  drop_seed:
    type: int
    default_value: 1
    description: "test only: seed of drop_probability"
    validation:
      bounds<>: [0, 2147483647]
  dynamics:  # the true model: private to the plant (nh_plant.params; the paper's values)
    m:
      type: double
      per_system: {two_wheel: 10.0, car: 20.0, hopping: 5.0, space: 5.0}
      description: mass (two-wheel, car); leg / link point mass (hopping, space)
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    J:
      type: double
      per_system: {two_wheel: 10.0, hopping: 10.0, space: 20.0}
      description: yaw inertia (two-wheel); body inertia about the pin (hopping); vehicle inertia (space)
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    p1:
      type: double
      per_system: {two_wheel: 1.0}
      description: two-wheel wheel / axle constant p1
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    p2:
      type: double
      per_system: {two_wheel: 1.0}
      description: two-wheel wheel / axle constant p2
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    I_f:
      type: double
      per_system: {car: 20.0}
      description: car front inertia
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    I_r:
      type: double
      per_system: {car: 20.0}
      description: car rear inertia
      validation:
        bounds<>: [1.0e-6, 1.0e6]
    l:
      type: double
      per_system: {car: 0.5, space: 1.0}
      description: car wheel base; space robot link length (m)
      validation:
        bounds<>: [1.0e-6, 1.0e6]
