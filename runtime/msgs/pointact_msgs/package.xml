<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pointact_msgs</name>
  <version>0.1.0</version>
  <description>ROS 2 definitions of pointact's DDS topics (grounding, instruction, VL features, robot state,
    VLM images, action chunks, health), wire-identical to runtime/msgs/idl/pointact_msgs.idl.</description>
  <maintainer email="pointact@example.invalid">pointact</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
