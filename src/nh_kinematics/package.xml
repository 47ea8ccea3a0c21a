<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nh_kinematics</name>
  <version>0.1.0</version>
  <description>Kinematic descriptions shared by stabilizer and tracker: constraint maps, chained forms, actuator maps, ROS message mapping. Pure numpy; no dynamics.</description>
  <maintainer email="maintainers@nh-stabilization.invalid">nh-stabilization maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <!-- the graph's topic types (graph_topics.py names them; nothing here imports them) -->
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nh_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- the exact derivations of test_kinematics_symbolic.py -->
  <test_depend>python3-sympy</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
