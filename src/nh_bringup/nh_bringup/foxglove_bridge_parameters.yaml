# Parameters of the live-view node (foxglove_bridge_node.py). Format: nh_node_tools/schema.py.
# Every parameter is read at start-up only (read_only).
foxglove_bridge:
  port:
    type: int
    default_value: 8765
    description: TCP port of the Foxglove WebSocket server (8765 is Foxglove's default; 0 = any free port)
    validation:
      bounds<>: [0, 65535]
  address:
    type: string
    default_value: 127.0.0.1
    description: address to listen on (127.0.0.1 - this host only; 0.0.0.0 serves other hosts too)
    validation:
      not_empty<>: []
  max_rate:
    type: double
    default_value: 30.0
    description: serve each topic's latest message this many times a second (0 = every message as it arrives)
    validation:
      bounds<>: [0.0, 100000.0]
  summary_file:
    type: string
    default_value: ""
    description: JSON summary written at shutdown ("" = none)
