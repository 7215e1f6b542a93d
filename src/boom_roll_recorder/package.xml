<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>boom_roll_recorder</name>
  <version>0.2.0</version>
  <description>A rosbag2 recorder in Python (rosbags): writer with a disk reserve, crash recovery, a typestore of the installed interfaces, the record node and CLI.</description>
  <maintainer email="boom-roll@example.com">boom_roll developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>boom_roll_common</exec_depend>
  <exec_depend>can_msgs</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-ruamel.yaml</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
