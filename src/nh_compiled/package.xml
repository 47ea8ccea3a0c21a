<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>nh_compiled</name>
  <version>0.1.0</version>
  <description>The project's one-state and batched Python code made into numba functions without restating it (the Specializer), with a disk cache of the machine code; numba is optional and imported only when a compiled core is asked for.</description>
  <maintainer email="maintainers@nh-stabilization.invalid">nh-stabilization maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <!-- numba (pip: numba, as pinned in requirements-bench.lock; Ubuntu: python3-numba) is
       optional: only `core: compiled` and the experiments' compiled engine import it,
       and they say so when it is missing. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
