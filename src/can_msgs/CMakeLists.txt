cmake_minimum_required(VERSION 3.8)
project(can_msgs)

# The raw CAN frame of ros2_socketcan, field for field the upstream can_msgs (ros_canopen), so
# the type name and its RIHS01 hash are upstream's: bags and graphs mix with theirs. Skip this
# package where ros-jazzy-can-msgs is installed (README.md).
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Frame.msg"
  DEPENDENCIES std_msgs
)

if(BUILD_TESTING)
  find_package(ament_cmake_pytest REQUIRED)
  # As boom_roll_msgs' CTest: the package's own install prefix on the paths colcon test gives.
  ament_add_pytest_test(test_frame test/test_frame.py
    APPEND_ENV PYTHONPATH=${CMAKE_INSTALL_PREFIX}/${PYTHON_INSTALL_DIR}
      AMENT_PREFIX_PATH=${CMAKE_INSTALL_PREFIX}
    APPEND_LIBRARY_DIRS ${CMAKE_INSTALL_PREFIX}/lib
    TIMEOUT 60)
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
