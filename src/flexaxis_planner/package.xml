<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flexaxis_planner</name>
  <version>0.1.0</version>
  <description>Motion laws for flexible axes (bang-bang, jerk-limited, input shapers, smooth laws) and the planner node that streams setpoints at servo rate.</description>
  <maintainer email="flexaxis@example.com">flexaxis developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>flexaxis_msgs_py</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- ruckig (Python) comes from pip: rosdep's `ruckig` is the C++ library. highspy (HiGHS, law optimal) from pip
       too (no rosdep key). See README, Running the nodes. -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
