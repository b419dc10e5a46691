<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mpd_l1_controller</name>
  <version>0.1.0</version>
  <description>L1 adaptive bottomhole-pressure controller actuating the MPD choke.</description>
  <maintainer email="mpd@example.com">MPD simulation team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mpd_common</exec_depend>
  <exec_depend>mpd_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
