"""ROS-free runtime: the rclpy subset the nodes use, on Eclipse Cyclone DDS.

ROS 2 Jazzy wire conventions, plus the backend seam (``nh_dds_runtime.seam``).
"""
