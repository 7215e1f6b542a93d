<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>boom_roll_controller</name>
  <version>0.2.0</version>
  <description>Triggered semi-active MR damper control of spray boom roll: trigger core (styles 1-6, wing, skyhook, terrain gate), its presets and the controller node.</description>
  <maintainer email="boom-roll@example.com">boom_roll developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>boom_roll_msgs</exec_depend>
  <exec_depend>boom_roll_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
