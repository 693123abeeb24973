<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>afc_ros</name>
  <version>0.1.0</version>
  <description>
    Robust adaptive fuzzy MIMO tracking control of a two-link manipulator (Han et al. 2022,
    after Tong, Tang and Wang 2000): numerical core, plant/controller/reference nodes,
    MCAP recording and bag analysis.
  </description>
  <maintainer email="dev@afc-ros.local">afc_ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- numba (the compiled per-tick kernels) comes from pip, requirements/base.txt: rosdistro's
       python3-numba key has no Ubuntu noble entry; without it, set implementation:=reference -->
  <!-- MCAP bags: the mcap and mcap-ros2-support Python libraries (pip; requirements/base.txt) -->
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>python3-lz4</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- an independent bag reader for the compatibility tests: rosbags (pip) -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
