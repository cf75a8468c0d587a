# dexphase_msgs: dexphase's session messages for a ROS 2 workspace (docs/hil.md, "ROS 2").
# Copy or link this folder into the workspace's src/ and build it with colcon; it is not
# part of dexphase's own build.
cmake_minimum_required(VERSION 3.8)
project(dexphase_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/HandState.msg"
  "msg/HandCommand.msg"
  "msg/Hello.msg"
  "msg/Session.msg"
  "msg/Event.msg"
  "msg/Heartbeat.msg"
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
