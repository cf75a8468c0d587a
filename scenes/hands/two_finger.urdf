<?xml version="1.0"?>
<!-- The planar two-finger hand of Hyde, Tremblay and Cutkosky (1995): two fingers of two
     revolute joints each, moving in the palm's x-z plane. Positive q flexes a finger towards
     the other one. See README.md. -->
<robot name="two_finger">
  <link name="palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0001041666667" ixy="0" ixz="0" iyy="0.0008541666667" iyz="0" izz="0.0008833333333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.14 0.04 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.14 0.04 0.03"/></geometry>
    </collision>
  </link>
  <link name="left_proximal">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="9.48e-06" ixy="0" ixz="0" iyy="9.48e-06" iyz="0" izz="9.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.06"/></geometry>
    </collision>
  </link>
  <link name="left_tip">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="7.039666667e-06" ixy="0" ixz="0" iyy="7.039666667e-06" iyz="0" izz="6.18e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.05"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.05"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="left_j1" type="revolute">
    <parent link="palm"/>
    <child link="left_proximal"/>
    <origin xyz="-0.04 0 -0.015" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="left_j2" type="revolute">
    <parent link="left_proximal"/>
    <child link="left_tip"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <link name="right_proximal">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="9.48e-06" ixy="0" ixz="0" iyy="9.48e-06" iyz="0" izz="9.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.06"/></geometry>
    </collision>
  </link>
  <link name="right_tip">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="7.039666667e-06" ixy="0" ixz="0" iyy="7.039666667e-06" iyz="0" izz="6.18e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.05"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.05"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="right_j1" type="revolute">
    <parent link="palm"/>
    <child link="right_proximal"/>
    <origin xyz="0.04 0 -0.015" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="right_j2" type="revolute">
    <parent link="right_proximal"/>
    <child link="right_tip"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
</robot>
