<?xml version="1.0"?>
<!--
  all_joints: a small test robot for pfc's URDF loader (not a real robot). It uses every joint
  type the loader supports, with a free-flyer added at the root `base` in all tests:
  - revolute: aligned axes (z with a non-trivial origin rpy, x, y), a negative axis (0 0 -1) and
    an unaligned unit axis (0.48 0.6 0.64);
  - continuous: aligned (y) and unaligned (0.8 0 0.6); each takes ONE angle in pfc's q;
  - prismatic: aligned (x) and unaligned (0 0.6 0.8);
  - fixed: between two movable joints (thigh -> knee_housing), a chain of two fixed joints
    (shin -> ankle_mid -> foot), fixed leaf links with mass (head_camera, merged into head) and
    without <inertial> (imu, wrist_frame, toe_tip);
  - a massless intermediate link between two movable joints (hip_cross, no <inertial>);
  - branching: `base` has five children.
  Joints are deliberately written in an order that is neither alphabetical by joint name nor by
  link name, to pin down the loader's ordering. 10 movable joints: nv = 16, nq = 17 (pfc).
-->
<robot name="all_joints">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <link name="base">
    <inertial>
      <origin xyz="0.02 -0.01 0.015" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.0189765" ixy="-0.00427458" ixz="-0.0046541" iyy="0.0321718" iyz="-0.00245874" izz="0.0421851"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.2 0.1"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.2 0.1"/></geometry>
    </collision>
  </link>
  <joint name="z_spine" type="revolute">
    <parent link="base"/>
    <child link="spine"/>
    <origin xyz="0.05 0 0.1" rpy="0.1 0.2 0.3"/>
    <axis xyz="0.48 0.6 0.64"/>
    <limit lower="-2" upper="2" effort="40" velocity="5"/>
  </joint>
  <link name="spine">
    <inertial>
      <origin xyz="0 0.01 0.12" rpy="0.3 0 -0.4"/>
      <mass value="1.5"/>
      <inertia ixx="0.0090625" ixy="0" ixz="0" iyy="0.0086125" iyz="0" izz="0.00205"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><box size="0.08 0.1 0.25"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><box size="0.08 0.1 0.25"/></geometry>
    </collision>
  </link>
  <joint name="neck" type="revolute">
    <parent link="spine"/>
    <child link="head"/>
    <origin xyz="0 0 0.26" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6" upper="1.6" effort="10" velocity="5"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.01 0 0.05" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000833333" ixy="0" ixz="0" iyy="0.000833333" iyz="0" izz="0.000833333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.1"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.1"/></geometry>
    </collision>
  </link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head"/>
    <child link="head_camera"/>
    <origin xyz="0.06 0 0.05" rpy="0 0.3 0"/>
  </joint>
  <link name="head_camera">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <mass value="0.05"/>
      <inertia ixx="6.5625e-06" ixy="0" ixz="0" iyy="6.5625e-06" iyz="0" izz="5.625e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.015" length="0.03"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.01 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.015" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="arm_shoulder" type="continuous">
    <parent link="base"/>
    <child link="upper_arm"/>
    <origin xyz="0.1 0.15 0.05" rpy="0 0 0.4"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="6"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0.02 -0.1" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00352858" ixy="6.04213e-05" ixz="-0.000296578" iyy="0.00343565" iyz="0.000602197" izz="0.000602441"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.2"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="elbow_slide" type="prismatic">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 -0.2" rpy="0.2 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="1"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000906667" ixy="0" ixz="0" iyy="0.000906667" iyz="0" izz="0.000106667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.16"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.16"/></geometry>
    </collision>
  </link>
  <joint name="wrist_frame_joint" type="fixed">
    <parent link="forearm"/>
    <child link="wrist_frame"/>
    <origin xyz="0 0 -0.16" rpy="0 0 1"/>
  </joint>
  <link name="wrist_frame"/>
  <joint name="slider" type="prismatic">
    <parent link="base"/>
    <child link="carriage"/>
    <origin xyz="-0.1 -0.1 0" rpy="0 0.5 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="0.3" effort="200" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.01 0 -0.02" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000773333" iyz="0" izz="0.00109333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.04"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.04"/></geometry>
    </collision>
  </link>
  <joint name="carriage_spin" type="revolute">
    <parent link="carriage"/>
    <child link="wheel"/>
    <origin xyz="0.05 0 -0.05" rpy="0.4 -0.3 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="wheel">
    <inertial>
      <origin xyz="0 0.005 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000131667" ixy="0" ixz="0" iyy="0.000131667" iyz="0" izz="0.00025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="base_to_imu" type="fixed">
    <parent link="base"/>
    <child link="imu"/>
    <origin xyz="0 0.05 0.06" rpy="0 0 1.2"/>
  </joint>
  <link name="imu"/>
  <joint name="leg_hip" type="revolute">
    <parent link="base"/>
    <child link="hip_cross"/>
    <origin xyz="-0.05 -0.05 -0.08" rpy="1.5708 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.6" upper="1.6" effort="60" velocity="5"/>
  </joint>
  <link name="hip_cross"/>
  <joint name="leg_hip2" type="revolute">
    <parent link="hip_cross"/>
    <child link="thigh"/>
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6" upper="1.6" effort="60" velocity="5"/>
  </joint>
  <link name="thigh">
    <inertial>
      <origin xyz="0.005 0 -0.1" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00444492" ixy="0" ixz="-0.000349658" iyy="0.00448" iyz="0" izz="0.000995083"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.2"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="knee_mount" type="fixed">
    <parent link="thigh"/>
    <child link="knee_housing"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0.3"/>
  </joint>
  <link name="knee_housing">
    <inertial>
      <origin xyz="0 0.01 0" rpy="0.2 0 0.1"/>
      <mass value="0.3"/>
      <inertia ixx="0.0001525" ixy="0" ixz="0" iyy="0.000125" iyz="0" izz="0.0001525"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.06 0.05"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.06 0.05"/></geometry>
    </collision>
  </link>
  <joint name="knee" type="revolute">
    <parent link="knee_housing"/>
    <child link="shin"/>
    <origin xyz="0 0 -0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.5" effort="60" velocity="5"/>
  </joint>
  <link name="shin">
    <inertial>
      <origin xyz="0 -0.005 -0.09" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0026325" ixy="0" ixz="0" iyy="0.00262694" iyz="0.000111189" izz="0.000410564"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.18"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.18"/></geometry>
    </collision>
  </link>
  <joint name="ankle_fix1" type="fixed">
    <parent link="shin"/>
    <child link="ankle_mid"/>
    <origin xyz="0 0 -0.18" rpy="0 0.1 0"/>
  </joint>
  <link name="ankle_mid"/>
  <joint name="ankle_fix2" type="fixed">
    <parent link="ankle_mid"/>
    <child link="foot"/>
    <origin xyz="0 0 -0.03" rpy="0 0 -0.2"/>
  </joint>
  <link name="foot">
    <inertial>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00019918" ixy="-5.82763e-05" ixz="0" iyy="0.000774153" iyz="0" izz="0.000913333"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.15 0.07 0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.15 0.07 0.03"/></geometry>
    </collision>
  </link>
  <joint name="toe_roll" type="continuous">
    <parent link="foot"/>
    <child link="toe"/>
    <origin xyz="0.12 0 -0.01" rpy="0 0 0"/>
    <axis xyz="0.8 0 0.6"/>
    <limit effort="5" velocity="10"/>
  </joint>
  <link name="toe">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.37175e-05" ixy="-5.2626e-07" ixz="1.89534e-06" iyy="1.69324e-05" iyz="-2.59612e-06" izz="4.26833e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.06 0.02"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.06 0.02"/></geometry>
    </collision>
  </link>
  <joint name="toe_tip_joint" type="fixed">
    <parent link="toe"/>
    <child link="toe_tip"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/>
  </joint>
  <link name="toe_tip"/>
</robot>
