# Parameters of the replay node (replay_node.py; its docstring explains them in detail).
# Format: nh_node_tools/schema.py. Every parameter is read at start-up only (read_only).
replay:
  bag:
    type: string
    default_value: ""
    description: the bag to replay - a rosbag2 bag directory, a run directory or an .mcap file (required; a damaged one is replayed as far as readable)
    validation:
      not_empty<>: []
  rate:
    type: double
    default_value: 1.0
    description: 1.0 = recorded speed, 2.0 = twice as fast, 0.0 = as fast as possible
    validation:
      bounds<>: [0.0, 1000.0]
  topics:
    type: string_array
    default_value: [/clock, /joint_states, /odom]
    description: topics to replay (their types come from the bag)
    validation:
      not_empty<>: []
  order:
    type: string
    default_value: stamp
    description: stamp (the publishers' order on the header-stamp timeline) or log (receive order and times, like ros2 bag play)
    validation:
      one_of<>: [[stamp, log]]
  publish_clock:
    type: bool
    default_value: true
    description: publish /clock from the replay timeline when /clock is not replayed
  clock_frequency:
    type: double
    default_value: 100.0
    description: /clock rate in Hz of bag time (publish_clock)
    validation:
      bounds<>: [0.0, 100000.0]
      gt<>: [0.0]
  wait_for_subscribers:
    type: int
    default_value: 0
    description: start only when every replayed topic (but /clock) has this many subscribers
    validation:
      bounds<>: [0, 1000]
  wait_timeout:
    type: double
    default_value: 30.0
    description: give up waiting for subscribers after this long (s)
    validation:
      bounds<>: [0.0, 86400.0]
      gt<>: [0.0]
  startup_delay:
    type: double
    default_value: 0.5
    description: wait this long (s) once connected
    validation:
      bounds<>: [0.0, 3600.0]
  flow_topic:
    type: string
    default_value: ""
    description: flow control - the topic whose messages answer the replayed ones ("" = off)
  flow_after:
    type: string
    default_value: /odom
    description: flow control - each message on this topic expects one answer on flow_topic
  flow_window:
    type: int
    default_value: 1
    description: flow control - at most this many unanswered messages
    validation:
      bounds<>: [1, 1000000]
  flow_timeout:
    type: double
    default_value: 5.0
    description: flow control - an answer missing this long (s) is logged and skipped
    validation:
      bounds<>: [0.0, 3600.0]
      gt<>: [0.0]
  depth:
    type: int
    default_value: 1000
    description: publisher history depth (reliable, volatile, keep-last)
    validation:
      bounds<>: [1, 1000000]
  summary_file:
    type: string
    default_value: ""
    description: JSON summary written at shutdown ("" = none)
