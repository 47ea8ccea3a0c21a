# Parameters of the adaptive tracker node (tracker_node.py): the only place their
# names, types, defaults and checks are written. Format: nh_node_tools/schema.py.
# Every parameter is read at start-up only (read_only). Defaults are the paper's
# gains; the shipped car.yaml uses k = 100 (README).
include: [graph_node, controller]

adaptive_tracker:
  law:
    type: string
    default_value: adaptive
    description: adaptive (12) or proportional (F = k e); computed torque needs a model (in-process only)
    validation:
      one_of<>: [[adaptive, proportional]]
  k:
    type: double
    default_value: 10.0
    description: gain k of (12) (the paper's; car.yaml - 100)
    validation:
      bounds<>: [0.0, 1.0e6]
      gt<>: [0.0]
  sigma:
    type: double
    default_value: 0.1
    description: leak sigma of (12)
    validation:
      bounds<>: [0.0, 1.0e6]
      gt<>: [0.0]
  beta:
    type: double
    default_value: 10.0
    description: adaptation gain beta of (12)
    validation:
      bounds<>: [0.0, 1.0e6]
      gt<>: [0.0]
  dt:
    type: double
    default_value: 0.002
    description: sample period of the trapezoidal adaptation (s)
    validation:
      bounds<>: [0.0, 1.0]
      gt<>: [0.0]
  effort_limit:
    type: double
    default_value: 1000.0
    description: efforts are clipped; adaptation freezes while saturated
    validation:
      bounds<>: [0.0, 1.0e9]
      gt<>: [0.0]
  max_desired_acceleration:
    type: double
    default_value: 1.0e6
    description: >
      a v_d message with an entry of vdot_d beyond this (abs) is rejected (outside_envelope;
      v_d itself is checked against state_envelope.velocity)
    validation:
      bounds<>: [0.0, 1.0e12]
      gt<>: [0.0]
  anti_windup:
    type: bool
    default_value: true
    description: freeze f, A, B while the efforts saturate
  max_input_age:
    type: double
    default_value: 0.2
    description: "realtime: zero effort when state / v_d are older (s; 0 = off)"
    validation:
      bounds<>: [0.0, 3600.0]
  stale_check_rate:
    type: double
    default_value: 100.0
    description: "realtime: how often the input age is checked (Hz)"
    validation:
      bounds<>: [0.0, 10000.0]
      gt<>: [0.0]
