<?xml version="1.0"?>
<package format="2">
  <name>sensor_msgs</name>
  <version>0.0.0</version>
  <description>The sensor_msgs messages Lagoon's ROS 1 bridge uses, copied unchanged from Debian 12's ros-sensor-msgs package.</description>
  <maintainer email="lagoon@localhost">Lagoon</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
