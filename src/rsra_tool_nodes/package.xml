<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rsra_tool_nodes</name>
  <version>0.1.0</version>
  <description>The ROS 2 nodes of the rsra-hil tools: MCAP recorder, replay, command echo, middleware ping-pong.</description>
  <maintainer email="rsra-hil@users.noreply.github.com">rsra-hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rsra_common</exec_depend>
  <exec_depend>rsra_msgs</exec_depend>
  <exec_depend>rsra_tools</exec_depend>
  <exec_depend>rsra_live</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- pip-only (no rosdep key): rosbags (the recorder's bag writer, via rsra_tools.bag).
       Install with python3 -m pip install rosbags  (version: requirements.lock) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
