<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flexaxis_sim</name>
  <version>0.1.0</version>
  <description>Simulated flexible axis (two-mass plant in a cascaded loop), residual-vibration metrics, the axis and monitor nodes, MCAP logging and bag analysis.</description>
  <maintainer email="flexaxis@example.com">flexaxis developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>flexaxis_msgs_py</exec_depend>
  <exec_depend>flexaxis_planner</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- mcap and rosbags (Python) come from pip: they have no rosdep key. See README, Running the nodes. -->
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>python3-lz4</exec_depend>

  <exec_depend>python3-pytest</exec_depend>  <!-- flexaxis_sim.testing: the pytest plugin for users' integration tests -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
