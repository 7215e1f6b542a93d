cmake_minimum_required(VERSION 3.8)
project(boom_roll_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ChassisState.msg"
  "msg/BoomState.msg"
  "msg/BoomHeights.msg"
  "msg/DamperCommand.msg"
  "msg/ControllerStatus.msg"
  "msg/SimTruth.msg"
  DEPENDENCIES std_msgs
)

if(BUILD_TESTING)
  find_package(ament_cmake_pytest REQUIRED)
  # The generated Python interfaces import from this package's install prefix (colcon test
  # does not put a package's own prefix on the paths) and match their .msg files.
  ament_add_pytest_test(test_interfaces test/test_interfaces.py
    APPEND_ENV PYTHONPATH=${CMAKE_INSTALL_PREFIX}/${PYTHON_INSTALL_DIR}
    APPEND_LIBRARY_DIRS ${CMAKE_INSTALL_PREFIX}/lib
    TIMEOUT 60)
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
