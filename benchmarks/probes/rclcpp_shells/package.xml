<?xml version="1.0"?>
<package format="3">
  <name>nh_rclcpp_shell_probe</name>
  <version>0.0.0</version>
  <description>Benchmark probe, not a product node: the per-message cost of a compiled
    (rclcpp) stabilizer shell in the node graph. See README.md beside this file.</description>
  <maintainer email="nh@example.invalid">nh</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <depend>rclcpp</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>nh_msgs</depend>
  <depend>std_msgs</depend>
  <export><build_type>ament_cmake</build_type></export>
</package>
