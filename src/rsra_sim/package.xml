<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rsra_sim</name>
  <version>0.1.0</version>
  <description>RSRA hover rotorcraft simulator node and stability augmentation (SAS) node.</description>
  <maintainer email="rsra-hil@users.noreply.github.com">rsra-hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rsra_common</exec_depend>
  <exec_depend>rsra_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- pip-only on Kilted (rosdep's python3-numba key resolves on Ubuntu bionic/focal only, not noble):
       numba, for the compiled per-step kernels. Install with python3 -m pip install numba
       (version: requirements.lock) -->
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
