<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dexphase_msgs</name>
  <version>0.1.0</version>
  <description>
    The messages of dexphase's hardware-in-the-loop sessions over DDS (hand state and
    command, handshake, session control, event records, heartbeats), as dexphase writes them
    with --naming ros2: a ROS 2 node built against this package reads and writes a session's
    topics directly.
  </description>
  <maintainer email="maintainers@example.org">dexphase maintainers</maintainer>
  <!-- the project declares no license yet: set it here when it does -->
  <license>TODO</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
