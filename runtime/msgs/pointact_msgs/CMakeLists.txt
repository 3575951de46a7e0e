# ROS 2 package for pointact's messages: copy this folder into a colcon workspace and build it there
# to echo pointact's topics from ROS 2. Not part of pointact's own build.
cmake_minimum_required(VERSION 3.16)
project(pointact_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  msg/GroundingPoint.msg msg/Grounding.msg msg/Instruction.msg msg/VlFeatures.msg msg/PrefixKv.msg msg/RobotState.msg
  msg/CompressedImage.msg msg/ActionChunk.msg msg/Health.msg msg/VlmHealth.msg msg/SimTick.msg)
ament_package()
