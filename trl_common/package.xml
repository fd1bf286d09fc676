<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trl_common</name>
  <version>0.1.0</version>
  <description>What every trl-ros process shares: the driver contract's data types and state files (pure Python), and the ROS layer the nodes share (node lifecycle, message conversion, reply cache). The simulator, the learner and a robot driver depend on it; none depends on another.</description>
  <maintainer email="maintainers@trl-ros.org">trl-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>trl_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
