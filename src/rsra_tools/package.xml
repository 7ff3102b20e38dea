<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rsra_tools</name>
  <version>0.1.0</version>
  <description>rsra-hil tools without ROS: the rsra command line, bags, runs, studies, benchmarks, analysis. Imports no rclpy; the nodes are in rsra_tool_nodes.</description>
  <maintainer email="rsra-hil@users.noreply.github.com">rsra-hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rsra_common</exec_depend>
  <exec_depend>rsra_msgs</exec_depend>
  <exec_depend>rsra_sim</exec_depend>
  <exec_depend>vibration_controller</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pip-only (no rosdep key): mcap, mcap-ros2-support, rosbags (bags), control (design, via vibration_controller). Install with
       python3 -m pip install mcap mcap-ros2-support rosbags control  (versions: requirements.lock)
       and foxglove-sdk for the live view (rsra_tools.live, the live view of rsra run),
       websockets for its benchmark client (rsra_tools.bench.live),
       numba for the compiled in-process loop (rsra_tools.runs.inproc_kernel; pip-only on Kilted:
       rosdep's python3-numba key resolves on Ubuntu bionic/focal only, not noble) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
