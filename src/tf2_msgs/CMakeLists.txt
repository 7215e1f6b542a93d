cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

# tf2's transform message, field for field upstream's tf2_msgs (ros2/geometry2), so the type
# name and its RIHS01 hash are upstream's: /tf and /tf_static mix with tf2_ros graphs and
# bags. Only TFMessage (what a broadcaster publishes). Skip this package where
# ros-jazzy-tf2-msgs is installed (README.md).
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
