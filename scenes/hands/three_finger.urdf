<?xml version="1.0"?>
<!-- Three fingers at 120 degrees around a round palm, each an abduction joint (about the finger's
     radial axis) and two flexion joints; positive flexion curls the tip towards the palm's axis. See README.md. -->
<robot name="three_finger">
  <link name="palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000585" ixy="0" ixz="0" iyy="0.000585" iyz="0" izz="0.00108"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.03"/></geometry>
    </collision>
  </link>
  <link name="f1_knuckle">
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
  <link name="f1_proximal">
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
  <link name="f1_tip">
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
  <joint name="f1_abd" type="revolute">
    <parent link="palm"/>
    <child link="f1_knuckle"/>
    <origin xyz="0.04 0 -0.015" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="f1_j1" type="revolute">
    <parent link="f1_knuckle"/>
    <child link="f1_proximal"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="f1_j2" type="revolute">
    <parent link="f1_proximal"/>
    <child link="f1_tip"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <link name="f2_knuckle">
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
  <link name="f2_proximal">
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
  <link name="f2_tip">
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
  <joint name="f2_abd" type="revolute">
    <parent link="palm"/>
    <child link="f2_knuckle"/>
    <origin xyz="-0.02 0.03464101615 -0.015" rpy="0 0 2.094395102"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="f2_j1" type="revolute">
    <parent link="f2_knuckle"/>
    <child link="f2_proximal"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="f2_j2" type="revolute">
    <parent link="f2_proximal"/>
    <child link="f2_tip"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <link name="f3_knuckle">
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
  <link name="f3_proximal">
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
  <link name="f3_tip">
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
  <joint name="f3_abd" type="revolute">
    <parent link="palm"/>
    <child link="f3_knuckle"/>
    <origin xyz="-0.02 -0.03464101615 -0.015" rpy="0 0 4.188790205"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="f3_j1" type="revolute">
    <parent link="f3_knuckle"/>
    <child link="f3_proximal"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="3" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
  <joint name="f3_j2" type="revolute">
    <parent link="f3_proximal"/>
    <child link="f3_tip"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="2" velocity="6"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>
</robot>
