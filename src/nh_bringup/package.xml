<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nh_bringup</name>
  <version>0.1.0</version>
  <description>What starts a system: graph runner, component container, configurations, MCAP recorder, replay and live-view nodes, demo.</description>
  <maintainer email="maintainers@nh-stabilization.invalid">nh-stabilization maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nh_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>nh_kinematics</exec_depend>
  <exec_depend>nh_plant</exec_depend>
  <exec_depend>nh_kinematic_stabilizer</exec_depend>
  <exec_depend>nh_adaptive_tracker</exec_depend>
  <exec_depend>nh_dds_runtime</exec_depend>
  <exec_depend>nh_node_tools</exec_depend>
  <exec_depend>nh_bag</exec_depend>
  <exec_depend>nh_analysis</exec_depend>
  <exec_depend>nh_experiments</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- analysis figures, soak test -->
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-psutil</exec_depend>
  <!-- analysis and replay (typestore); not the recorder on rclpy -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- Python packages without a rosdep key (install with pip, versions in
       requirements.lock):
       pip: foxglove-sdk (live view: foxglove_bridge)
  -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
