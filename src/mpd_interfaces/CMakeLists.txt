cmake_minimum_required(VERSION 3.16)
project(mpd_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TopsideFrame.msg"
  "msg/BottomholeTruthFrame.msg"
  "msg/BottomholeEstimateFrame.msg"
  "msg/TopsideMeasurement.msg"
  "msg/BottomholeTelemetry.msg"
  "msg/BottomholeTruth.msg"
  "msg/BottomholeEstimate.msg"
  "msg/ChokeCommand.msg"
  "msg/ControllerState.msg"
  "msg/ScenarioEvent.msg"
  "msg/RigStatus.msg"
  "msg/AppliedChange.msg"
  "msg/ObserverProgress.msg"
  "msg/Alarm.msg"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
