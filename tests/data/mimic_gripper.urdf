<?xml version="1.0"?>
<!-- A parallel gripper with one actuated joint: `grip` slides the left finger in; the
     right finger slides with it (a prismatic follower, multiplier -1 on a mirrored axis)
     and both tips tilt with it (revolute followers of a prismatic leader, with offsets).
     Fingers hang along -z from the palm. Used by the mimic tests. -->
<robot name="mimic_gripper">
  <link name="palm">
    <inertial><mass value="0.3"/><inertia ixx="3e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="4e-4"/></inertial>
    <collision><geometry><box size="0.06 0.1 0.02"/></geometry></collision>
  </link>
  <link name="left_finger">
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.05"/>
      <inertia ixx="1.6e-5" ixy="0" ixz="0" iyy="1.6e-5" iyz="0" izz="2e-6"/></inertial>
    <collision><origin xyz="0 0 -0.03"/><geometry><box size="0.02 0.01 0.06"/></geometry></collision>
  </link>
  <link name="left_tip">
    <inertial><origin xyz="0 0 -0.015"/><mass value="0.02"/>
      <inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="5e-7"/></inertial>
    <collision><origin xyz="0 0 -0.015"/><geometry><box size="0.02 0.01 0.03"/></geometry></collision>
    <collision><origin xyz="0 0 -0.03"/><geometry><sphere radius="0.006"/></geometry></collision>
  </link>
  <link name="right_finger">
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.05"/>
      <inertia ixx="1.6e-5" ixy="0" ixz="0" iyy="1.6e-5" iyz="0" izz="2e-6"/></inertial>
    <collision><origin xyz="0 0 -0.03"/><geometry><box size="0.02 0.01 0.06"/></geometry></collision>
  </link>
  <link name="right_tip">
    <inertial><origin xyz="0 0 -0.015"/><mass value="0.02"/>
      <inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="5e-7"/></inertial>
    <collision><origin xyz="0 0 -0.015"/><geometry><box size="0.02 0.01 0.03"/></geometry></collision>
    <collision><origin xyz="0 0 -0.03"/><geometry><sphere radius="0.006"/></geometry></collision>
  </link>
  <joint name="grip" type="prismatic">
    <parent link="palm"/><child link="left_finger"/>
    <origin xyz="0 0.04 -0.01"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.005" upper="0.035" effort="40" velocity="0.2"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="left_tilt" type="revolute">
    <parent link="left_finger"/><child link="left_tip"/>
    <origin xyz="0 0 -0.06"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="5" velocity="2"/>
    <mimic joint="grip" multiplier="5" offset="0.05"/>
  </joint>
  <joint name="right_grip" type="prismatic">
    <parent link="palm"/><child link="right_finger"/>
    <origin xyz="0 -0.04 -0.01"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.036" upper="0.006" effort="40" velocity="0.2"/>
    <mimic joint="grip" multiplier="-1"/>
  </joint>
  <joint name="right_tilt" type="revolute">
    <parent link="right_finger"/><child link="right_tip"/>
    <origin xyz="0 0 -0.06"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="5" velocity="2"/>
    <mimic joint="grip" multiplier="-5" offset="-0.05"/>
  </joint>
</robot>
