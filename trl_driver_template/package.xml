<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trl_driver_template</name>
  <version>0.1.0</version>
  <description>A complete, documented example robot driver for trl-ros (a base on a grid), written from the driver contract alone: copy it and put your robot in place of GridRobot.</description>
  <maintainer email="maintainers@trl-ros.org">trl-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>trl_msgs</exec_depend>
  <exec_depend>trl_common</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
