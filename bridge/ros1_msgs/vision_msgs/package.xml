<?xml version="1.0"?>
<package format="2">
  <name>vision_msgs</name>
  <version>0.0.2</version>
  <description>The vision_msgs messages Lagoon's ROS 1 bridge uses, copied unchanged from ros-perception/vision_msgs at tag 0.0.2 (noetic-devel, the ROS 1 release).</description>
  <maintainer email="lagoon@localhost">Lagoon</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
</package>
