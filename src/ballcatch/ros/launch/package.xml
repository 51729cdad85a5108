<?xml version="1.0"?>
<!-- A ROS package only so that roslaunch can find the nodes: ROS_PACKAGE_PATH must hold this
     folder and BALLCATCH_PYTHON the interpreter that has ballcatch (the `node` wrapper execs it). -->
<package format="2">
  <name>ballcatch</name>
  <version>0.1.0</version>
  <description>ballcatch's ROS 1 node graph (launch files and a node wrapper).</description>
  <maintainer email="ballcatch@example.org">ballcatch</maintainer>
  <license>MIT</license>
  <exec_depend>robot_state_publisher</exec_depend>
</package>
