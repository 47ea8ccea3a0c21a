"""rosbag2-compatible MCAP recording for the node graph (pure Python, no ROS, no DDS).

``writer.BagWriter`` writes one ``.mcap`` the way rosbag2's MCAP storage plugin does;
``reader.open_bag`` reads it back (also truncated or damaged files, with a ``BagDamage``
list); ``check.check_structure`` validates a file byte by byte;
``message_definition.message_definition_text`` builds the ``ros2msg`` schema text;
``qos.qos_profiles_yaml`` builds ``offered_qos_profiles``.  CLIs:
``python -m nh_bag.check BAG``, ``python -m nh_bag.info BAG`` (a bag directory, run
directory or ``.mcap``); the throughput benchmark is ``benchmarks/bag_bench.py``.
(Submodules are not imported here, so the CLIs run cleanly under ``python -m``.)
"""
