<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mpd_rig</name>
  <version>0.1.0</version>
  <description>Rig runner of the MPD simulation: starts the plant, estimator and controller nodes, drives time, plays scenarios, records bags and checks results.</description>
  <maintainer email="mpd@example.com">MPD simulation team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>mpd_common</exec_depend>
  <exec_depend>mpd_plant_sim</exec_depend>
  <exec_depend>mpd_estimator</exec_depend>
  <exec_depend>mpd_l1_controller</exec_depend>
  <exec_depend>mpd_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- rosbags reads messages recorded under an older definition of their type (migrate.py) -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- mcap has no rosdep key: mcap-ros2-support's pip key installs it -->
  <exec_depend>dask</exec_depend>
  <exec_depend>distributed</exec_depend>
  <!-- dask and distributed (mpd-montecarlo on Dask workers) have no rosdep key yet: the
       PyPI names, installed from requirements/requirements.txt -->
  <!-- the live view's Foxglove WebSocket server (observers/live.py) -->
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-grimp-pip</test_depend>
  <!-- the WebSocket client of the live view's tests -->
  <test_depend>python3-tornado</test_depend>
  <test_depend>diagnostic_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
