<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nh_experiments</name>
  <version>0.1.0</version>
  <description>In-process closed-loop simulator (the node graph's reference, no middleware) and the paper's experiments: reproduction, Theorem 1 sweep, baselines, car law search, plots.</description>
  <maintainer email="maintainers@nh-stabilization.invalid">nh-stabilization maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>nh_kinematics</exec_depend>
  <exec_depend>nh_compiled</exec_depend>
  <exec_depend>nh_kinematic_stabilizer</exec_depend>
  <exec_depend>nh_adaptive_tracker</exec_depend>
  <exec_depend>nh_plant</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
