# Parameters of the recorder node (recorder_node.py). Format: nh_node_tools/schema.py.
# Every parameter is read at start-up only (read_only).
recorder:
  bag_path:
    type: string
    default_value: bag
    description: the rosbag2 bag directory to create (metadata.yaml + <name>_0.mcap), as ros2 bag record -o; a path ending in .mcap writes that one file instead
    validation:
      not_empty<>: []
  flush_every:
    type: double
    default_value: 1.0
    description: close a chunk at least this often (s), so a killed run loses at most that
    validation:
      bounds<>: [0.0, 3600.0]
      gt<>: [0.0]
  metadata_file:
    type: string
    default_value: ""
    description: YAML file whose content is stored in the bag's nh_run record ("" = none)
  summary_file:
    type: string
    default_value: ""
    description: JSON summary written at shutdown ("" = none)
