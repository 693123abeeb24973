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

  <!-- Every key below is a rosdep key or a Jazzy package (rosdistro: rosdep/python.yaml,
       jazzy/distribution.yaml); test/package/test_package.py checks them against what the code imports. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- the compiled per-tick kernels; without numba, set implementation:=reference -->
  <exec_depend>python3-numba</exec_depend>
  <!-- arms from their URDF (afc_ros/core/urdf.py): Pinocchio, released for Jazzy (pip: pin) -->
  <exec_depend>pinocchio</exec_depend>
  <!-- MCAP bags: mcap and its ROS 2 decoder (pip); mcap brings the lz4 and zstandard codecs -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- studies and tuning (afc_ros/study, afc_ros/tune): dask, distributed and optuna have no rosdep
       key (rosdistro 8468e88: neither rosdep/python.yaml nor base.yaml lists them); pip installs
       them from requirements/base.txt and setup.py's install_requires -->
  <!-- launch/afc.launch.py, and `ros2 launch` itself -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>ros2launch</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <!-- the linters the suite runs (test/package/test_lint.py, setup.cfg [flake8], [importlinter]);
       import-linter has no rosdep key (not in rosdep/python.yaml when searched, 2026-12-22):
       pip installs it from requirements/base.txt -->
  <test_depend>python3-flake8</test_depend>
  <!-- an independent engine for the URDF arms' dynamics (pip; the test arms' URDFs come from the
       example-robot-data wheel, which has no rosdep key: requirements/base.txt installs both) -->
  <test_depend>python3-mujoco-pip</test_depend>
  <!-- an independent reader of rosbag2 bags for the compatibility tests (pip) -->
  <test_depend>python3-rosbags-pip</test_depend>
  <!-- the study tests find a killed worker's process -->
  <test_depend>python3-psutil</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
