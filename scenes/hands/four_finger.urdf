<?xml version="1.0"?>
<!-- Four fingers at 90 degrees around a square palm (middle +x, index +y, thumb -x, ring -y), each an
     abduction joint (about the finger's radial axis) and two flexion joints; positive flexion curls
     the tip towards the palm's axis. See README.md. -->
<robot name="four_finger">
  <link name="palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0008925" ixy="0" ixz="0" iyy="0.0008925" iyz="0" izz="0.00168"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.03"/></geometry>
    </collision>
  </link>
  <link name="middle_knuckle">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.966666667e-07" ixy="0" ixz="0" iyy="2.966666667e-07" iyz="0" izz="4.266666667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.01"/></geometry>
    </collision>
  </link>
  <link name="middle_proximal">
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="5.608333333e-06" ixy="0" ixz="0" iyy="5.608333333e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="middle_tip">
    <inertial>
      <origin xyz="0 0 -0.024" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="3.711733333e-06" ixy="0" ixz="0" iyy="3.711733333e-06" iyz="0" izz="4.944e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.04"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.04"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="middle_abd" type="revolute">
    <parent link="palm"/>
    <child link="middle_knuckle"/>
    <origin xyz="0.04 0 -0.015" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="middle_j1" type="revolute">
    <parent link="middle_knuckle"/>
    <child link="middle_proximal"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="middle_j2" type="revolute">
    <parent link="middle_proximal"/>
    <child link="middle_tip"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <link name="index_knuckle">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.966666667e-07" ixy="0" ixz="0" iyy="2.966666667e-07" iyz="0" izz="4.266666667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.01"/></geometry>
    </collision>
  </link>
  <link name="index_proximal">
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="5.608333333e-06" ixy="0" ixz="0" iyy="5.608333333e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="index_tip">
    <inertial>
      <origin xyz="0 0 -0.024" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="3.711733333e-06" ixy="0" ixz="0" iyy="3.711733333e-06" iyz="0" izz="4.944e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.04"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.04"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="index_abd" type="revolute">
    <parent link="palm"/>
    <child link="index_knuckle"/>
    <origin xyz="0 0.04 -0.015" rpy="0 0 1.570796327"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="index_j1" type="revolute">
    <parent link="index_knuckle"/>
    <child link="index_proximal"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="index_j2" type="revolute">
    <parent link="index_proximal"/>
    <child link="index_tip"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <link name="thumb_knuckle">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.966666667e-07" ixy="0" ixz="0" iyy="2.966666667e-07" iyz="0" izz="4.266666667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.01"/></geometry>
    </collision>
  </link>
  <link name="thumb_proximal">
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="5.608333333e-06" ixy="0" ixz="0" iyy="5.608333333e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="thumb_tip">
    <inertial>
      <origin xyz="0 0 -0.024" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="3.711733333e-06" ixy="0" ixz="0" iyy="3.711733333e-06" iyz="0" izz="4.944e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.04"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.04"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="thumb_abd" type="revolute">
    <parent link="palm"/>
    <child link="thumb_knuckle"/>
    <origin xyz="-0.04 0 -0.015" rpy="0 0 3.141592654"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="thumb_j1" type="revolute">
    <parent link="thumb_knuckle"/>
    <child link="thumb_proximal"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="thumb_j2" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_tip"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <link name="ring_knuckle">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.966666667e-07" ixy="0" ixz="0" iyy="2.966666667e-07" iyz="0" izz="4.266666667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.016 0.016 0.01"/></geometry>
    </collision>
  </link>
  <link name="ring_proximal">
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="5.608333333e-06" ixy="0" ixz="0" iyy="5.608333333e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="ring_tip">
    <inertial>
      <origin xyz="0 0 -0.024" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="3.711733333e-06" ixy="0" ixz="0" iyy="3.711733333e-06" iyz="0" izz="4.944e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.04"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.04"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="ring_abd" type="revolute">
    <parent link="palm"/>
    <child link="ring_knuckle"/>
    <origin xyz="0 -0.04 -0.015" rpy="0 0 4.71238898"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="ring_j1" type="revolute">
    <parent link="ring_knuckle"/>
    <child link="ring_proximal"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="ring_j2" type="revolute">
    <parent link="ring_proximal"/>
    <child link="ring_tip"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
</robot>
