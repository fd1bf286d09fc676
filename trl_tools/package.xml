<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trl_tools</name>
  <version>0.1.0</version>
  <description>The trl command line (health report, training launcher) and rosbag recording for trl-ros.</description>
  <maintainer email="maintainers@trl-ros.org">trl-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>trl_msgs</exec_depend>
  <exec_depend>trl_common</exec_depend>
  <exec_depend>trl_sim</exec_depend>
  <exec_depend>trl_learning</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
