"""The project's node policy, the same on both backends (real rclpy or nh_dds_runtime).

- :mod:`nh_node_tools.schema`: the parameter schemas (one YAML file per node, in the
  node's package): loading, per-system defaults, validation, ``resolve`` for the
  graph runner, the in-process simulator and the offline re-run. ROS-free.
- :mod:`nh_node_tools.node_tools`: ``run_node`` / ``run_nodes`` (a node's ``main()``:
  refusals as one line and exit code 2, warnings about ignored overrides),
  ``declare_from_schema`` (descriptors with ranges, read-only), scheduling
  (``thread_priority``, ``cpu_affinity``), topic QoS, CPU and memory statistics,
  ``write_node_summary``.
- :mod:`nh_node_tools.publisher_watch`: ``PublisherWatch`` (publishers matched to each
  input, against ``expected_publishers``).
- :mod:`nh_node_tools.on_demand`: ``read_on_demand`` / ``take_waiting``: an input the
  node takes when it needs it, waking no executor (rclcpp's ``Subscription::take``).
- :mod:`nh_node_tools.files`: summaries written atomically (temp + rename), read once
  finished; ``EXIT_DISK_FULL``. ROS-free (the graph runner uses it).
- :mod:`nh_node_tools.dds_log`: Cyclone DDS's own log lines, one of a kind per second.
- :mod:`nh_node_tools.readme_tables`: the README's parameter tables from the schemas.

Nothing here is imported by this ``__init__``: the ROS-free parts are usable
without a ROS backend.
"""
