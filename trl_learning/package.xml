<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trl_learning</name>
  <version>0.1.0</version>
  <description>Tendency RL: tendency reward, phase administrator, keyframes and the A3C learner, with the policy, tendency and curriculum nodes.</description>
  <maintainer email="maintainers@trl-ros.org">trl-ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>trl_msgs</exec_depend>
  <exec_depend>trl_common</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <!-- only the tests use trl_sim's tasks: the learner itself runs against any driver -->
  <test_depend>trl_sim</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
