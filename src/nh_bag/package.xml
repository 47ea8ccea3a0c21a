<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nh_bag</name>
  <version>0.1.0</version>
  <description>rosbag2-compatible MCAP bags in pure Python (no ROS, no DDS): writer, recovering reader, independent checker, bag directories, schemas and offered QoS.</description>
  <maintainer email="maintainers@nh-stabilization.invalid">nh-stabilization maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- schema parsing and the typestore of the reader; not needed by the writer -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- Python packages without a rosdep key (install with pip, versions in
       requirements.lock):
       pip: mcap (the writer)
       pip: zstandard (chunk compression: writer, reader and check)
       pip: lz4 (lz4 chunks of other writers: reader and check)
  -->

  <test_depend>python3-pytest</test_depend>
  <!-- the sample traffic's custom message (its .msg from the share directory) -->
  <test_depend>nh_msgs</test_depend>
  <!-- tests only, without a rosdep key (requirements.lock):
       pip: mcap-ros2-support (the mcap_ros2 reader the round trip is compared with)
  -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
