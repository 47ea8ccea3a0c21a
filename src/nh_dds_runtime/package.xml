<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nh_dds_runtime</name>
  <version>0.1.0</version>
  <description>ROS-free runtime: the rclpy subset the nodes use, on Eclipse Cyclone DDS with ROS 2 wire conventions, plus the backend seam.</description>
  <maintainer email="maintainers@nh-stabilization.invalid">nh-stabilization maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- the ROS-free backend: message definitions from rosbags' Jazzy typestore -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- runtime benchmark (bench.py) -->
  <exec_depend>python3-psutil</exec_depend>
  <!-- no rosdep key (the rosdep key "cyclonedds" is the C library, not its Python
       binding); install with pip, version in requirements.lock:
       pip: cyclonedds (the ROS-free backend; supported versions: README, Running without ROS)
  -->
  <!-- the seam's rclpy backend -->
  <exec_depend>rclpy</exec_depend>
  <!-- interfaces the runtime itself uses (clock, /clock, defaults, parameter values
       and services, /rosout, ros_discovery_info, ~/get_type_description) -->
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>service_msgs</exec_depend>
  <exec_depend>type_description_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rmw_dds_common</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
