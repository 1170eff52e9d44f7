<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>insect_stability</name>
  <version>0.1.0</version>
  <description>Trim, stability derivatives, system matrix, eigenmodes and system identification of hovering insects (pure library: no ROS dependency).</description>
  <maintainer email="insect-hover@example.org">insect-hover team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>insect_aero</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
