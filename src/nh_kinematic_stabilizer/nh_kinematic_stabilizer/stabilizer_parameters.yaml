# Parameters of the kinematic stabilizer node (stabilizer_node.py): the only place
# their names, types, defaults and checks are written. Format: nh_node_tools/schema.py.
# Every parameter is read at start-up only (read_only).
include: [graph_node, controller, compiled_core]

kinematic_stabilizer:
  goal:
    type: double_array
    per_system:
      two_wheel: [0.0, 0.0, 0.0]
      car: [0.0, 0.0, 0.0, 0.0]
      hopping: [0.0, 0.0, 2.0]
      space: [0.0, 0.0, 1.3089969389957472]  # (0, 0, 75 deg)
    description: goal configuration (the paper's; mobile robots - any pose with zero steering)
    validation:
      size_of_default<>: []
      element_bounds<>: [-1000.0, 1000.0]
  law:
    type: string
    per_system:
      two_wheel: rho_exponential
      car: rho_exponential_4
      hopping: rho_exponential
      space: rho_exponential
    description: rho_exponential (10), smooth_time_varying (9), rho_exponential_4 (car)
    validation:
      one_of<>: [[rho_exponential, smooth_time_varying, rho_exponential_4]]
  eps:
    type: double
    default_value: 0.001
    description: "Theorem 1 ball: v_d blends to zero for rho <= eps"
    validation:
      bounds<>: [0.0, 1000.0]
      gt<>: [0.0]
  singular_margin:
    type: double
    default_value: 0.001
    description: distance to the chart's singular set below which v_d = 0 (status SINGULAR)
    validation:
      bounds<>: [0.0, 10.0]
  time_scale:
    type: double
    default_value: 1.0
    description: "a in w_a(t, z) = a w(a t, z): slower or faster kinematic law"
    validation:
      bounds<>: [0.0, 1000.0]
      gt<>: [0.0]
  max_state_age:
    type: double
    default_value: 0.2
    description: "realtime: publish nothing for older states (s; 0 = off)"
    validation:
      bounds<>: [0.0, 3600.0]
