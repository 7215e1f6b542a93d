<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>boom_roll_study</name>
  <version>0.2.0</version>
  <description>The study's tools: bag reports with statistics and plots, the simulation experiments, tuning, model validation and the stationary wing-raise test.</description>
  <maintainer email="boom-roll@example.com">boom_roll developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>boom_roll_common</exec_depend>
  <exec_depend>boom_roll_controller</exec_depend>
  <exec_depend>boom_roll_sim</exec_depend>
  <exec_depend>boom_roll_recorder</exec_depend>
  <exec_depend>boom_roll_bringup</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
