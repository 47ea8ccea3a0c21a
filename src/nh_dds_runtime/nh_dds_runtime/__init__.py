"""ROS-free runtime: the rclpy subset the nodes use, on Eclipse Cyclone DDS with ROS 2 wire conventions, plus the backend seam."""
