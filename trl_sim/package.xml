<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trl_sim</name>
  <version>0.1.0</version>
  <description>MuJoCo tasks of the Tendency RL paper (Maze, grasp, conveyance, pick-and-place) with reset-to-arbitrary-state, and the sim node that serves them over ROS 2.</description>
  <maintainer email="maintainers@trl-ros.org">trl-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>trl_msgs</exec_depend>
  <exec_depend>trl_common</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
