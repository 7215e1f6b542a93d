<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>can_msgs</name>
  <version>2.0.0</version>
  <description>can_msgs/msg/Frame, the raw CAN frame type of ros2_socketcan, defined field for field as upstream's can_msgs (ros_canopen) so its type name and RIHS01 hash are the same; built here because ROS 2 Jazzy on PyPI has no can_msgs. Where ros-jazzy-can-msgs is installed, skip this package: colcon build --packages-skip can_msgs.</description>
  <maintainer email="boom-roll@example.com">boom_roll developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <test_depend>ament_cmake_pytest</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>python3-pytest</test_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
