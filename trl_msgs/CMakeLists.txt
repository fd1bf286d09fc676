cmake_minimum_required(VERSION 3.8)
project(trl_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

# One list, so the generator, the docs and the tests agree on what the package offers.
set(msg_files
  "msg/Action.msg"
  "msg/TaskState.msg"
  "msg/Observation.msg"
  "msg/RewardTerms.msg"
  "msg/LabelledEpisode.msg"
  "msg/PhaseStatus.msg"
  "msg/KeyframeSet.msg"
  "msg/TrainingStats.msg"
  "msg/TaskSpec.msg"
  "msg/StepResult.msg"
  "msg/TendencyWeights.msg"
)
set(srv_files
  "srv/Reset.srv"
  "srv/Step.srv"
  "srv/StepBatch.srv"
  "srv/SetState.srv"
  "srv/GetState.srv"
  "srv/EvaluateTendency.srv"
  "srv/SubmitEpisodes.srv"
  "srv/SampleStart.srv"
  "srv/ReportOutcome.srv"
  "srv/SetKeyframes.srv"
)
set(action_files
  "action/TrainTendency.action"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  ${srv_files}
  ${action_files}
  DEPENDENCIES std_msgs sensor_msgs geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
