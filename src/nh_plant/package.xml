<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nh_plant</name>
  <version>0.1.0</version>
  <description>Plant simulator for the four nonholonomic systems: true dynamics, publishes JointState and Odometry at 500 Hz.</description>
  <maintainer email="maintainers@nh-stabilization.invalid">nh-stabilization maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nh_msgs</exec_depend>
  <exec_depend>nh_kinematics</exec_depend>
  <exec_depend>nh_compiled</exec_depend>
  <exec_depend>nh_dds_runtime</exec_depend>
  <exec_depend>nh_node_tools</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- the independent full models of test/plant_reference.py -->
  <test_depend>python3-sympy</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
