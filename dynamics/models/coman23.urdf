<?xml version="1.0"?>
<!--
  coman23: pfc's built-in 23-joint humanoid with the structure of IIT's CoMan
  (COmpliant huMANoid): 3 torso joints, 4 per arm, 6 per leg, with CoMan's joint names,
  axes (including the 20-degree tilted WaistLat axis), joint limits and a similar mass
  distribution. It is an original simplified model, not IIT's URDF: every link is a box or
  a cylinder, and each inertia tensor is the one of that solid (some rotated, giving products
  of inertia, some given in a rotated inertial frame), with the centre of mass offset from the
  link origin.

  Frames: root link `pelvis` (2.1 kg, the free-flyer body); x forward, y left, z up at q = 0,
  legs straight, soles flat at z = -0.51 below the pelvis origin. About 30.94 kg, 0.95 m tall.
  Fixed frames (massless links on fixed joints): l_sole, r_sole (sole centre under the ankle,
  z up, x forward), the sole corners {l,r}_sole_{front,back}_{left,right} at x = +0.13 / -0.07,
  y = +/-0.05 in the sole frame, and l_hand, r_hand (end of the forearm, hand included in the
  forearm's mass). `head` is a link with mass on a fixed joint (merged into `torso`).
-->
<robot name="coman23">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="blue"><color rgba="0.2 0.35 0.7 1"/></material>
  <link name="pelvis">
    <inertial>
      <origin xyz="-0.02 0 0.035" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.00709493" ixy="0" ixz="4.91302e-05" iyy="0.0031675" iyz="0" izz="0.00741257"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.1 0.18 0.09"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.02 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.1 0.18 0.09"/></geometry>
    </collision>
  </link>
  <joint name="WaistLat" type="revolute">
    <parent link="pelvis"/>
    <child link="waist_lat"/>
    <origin xyz="0.02 0 0.1" rpy="0 0 0"/>
    <axis xyz="0.9396926207859084 0 0.3420201433256687"/>
    <limit lower="-0.5236" upper="0.5235" effort="45" velocity="4"/>
  </joint>
  <link name="waist_lat">
    <inertial>
      <origin xyz="0 -0.01 0.02" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="0.000407917" ixy="0" ixz="0" iyy="0.000281365" iyz="-1.77561e-05" izz="0.000456552"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.06 0.08 0.05"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.06 0.08 0.05"/></geometry>
    </collision>
  </link>
  <joint name="WaistSag" type="revolute">
    <parent link="waist_lat"/>
    <child link="waist_sag"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3491" upper="0.8727" effort="45" velocity="4"/>
  </joint>
  <link name="waist_sag">
    <inertial>
      <origin xyz="-0.002 0.003 0.01" rpy="1.5708 0 0"/>
      <mass value="0.75"/>
      <inertia ixx="0.000629688" ixy="0" ixz="0" iyy="0.000629688" iyz="0" izz="0.000459375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="WaistYaw" type="revolute">
    <parent link="waist_sag"/>
    <child link="torso"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3963" upper="1.3962" effort="45" velocity="4"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="-0.035 0 0.11" rpy="0 0 0"/>
      <mass value="6.6"/>
      <inertia ixx="0.0438734" ixy="0" ixz="-0.00126205" iyy="0.031295" iyz="0" izz="0.0314216"/>
    </inertial>
    <visual>
      <origin xyz="-0.025 0 0.095" rpy="0 0 0"/>
      <geometry><box size="0.13 0.2 0.2"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="-0.025 0 0.095" rpy="0 0 0"/>
      <geometry><box size="0.13 0.2 0.2"/></geometry>
    </collision>
  </link>
  <joint name="neck_joint" type="fixed">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="-0.01 0 0.18" rpy="0 0 0"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.01 0 0.06" rpy="0 0 0.2"/>
      <mass value="0.8"/>
      <inertia ixx="0.00176667" ixy="0" ixz="0" iyy="0.00192" iyz="0" izz="0.00176667"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.12 0.11 0.12"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.12 0.11 0.12"/></geometry>
    </collision>
  </link>
  <joint name="RShSag" type="revolute">
    <parent link="torso"/>
    <child link="r_shoulder_sag"/>
    <origin xyz="-0.015 -0.08 0.16" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.4034" upper="1.6581" effort="30" velocity="5"/>
  </joint>
  <link name="r_shoulder_sag">
    <inertial>
      <origin xyz="0.01 -0.035 0" rpy="0 0 0"/>
      <mass value="0.57"/>
      <inertia ixx="0.000398357" ixy="-1.74333e-05" ixz="0" iyy="0.000347393" iyz="0" izz="0.00040375"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.035 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.07 0.06"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 -0.035 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.07 0.06"/></geometry>
    </collision>
  </link>
  <joint name="RShLat" type="revolute">
    <parent link="r_shoulder_sag"/>
    <child link="r_shoulder_lat"/>
    <origin xyz="0 -0.075 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.094" upper="0.31415" effort="30" velocity="5"/>
  </joint>
  <link name="r_shoulder_lat">
    <inertial>
      <origin xyz="-0.004 0 -0.008" rpy="0 0 0"/>
      <mass value="0.78"/>
      <inertia ixx="0.000481" ixy="0" ixz="0" iyy="0.000481" iyz="0" izz="0.000325"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.07"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.07"/></geometry>
    </collision>
  </link>
  <joint name="RShYaw" type="revolute">
    <parent link="r_shoulder_lat"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 0 -0.045" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="30" velocity="5"/>
  </joint>
  <link name="r_upper_arm">
    <inertial>
      <origin xyz="0.002 -0.007 -0.06" rpy="0 0 0"/>
      <mass value="1.05"/>
      <inertia ixx="0.00193684" ixy="-2.18136e-05" ixz="-0.000143611" iyy="0.00191823" iyz="-0.000217409" izz="0.000519932"/>
    </inertial>
    <visual>
      <origin xyz="0.005 0 -0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.14"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.005 0 -0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="RElbj" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0.015 0 -0.135" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3562" upper="0" effort="25" velocity="5"/>
  </joint>
  <link name="r_forearm">
    <inertial>
      <origin xyz="-0.012 0 -0.1" rpy="0 -0.05 0"/>
      <mass value="1.25"/>
      <inertia ixx="0.00575542" ixy="0" ixz="0" iyy="0.00575542" iyz="0" izz="0.00049"/>
    </inertial>
    <visual>
      <origin xyz="-0.0125 0 -0.115" rpy="0 -0.05 0"/>
      <geometry><cylinder radius="0.028" length="0.23"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.0125 0 -0.115" rpy="0 -0.05 0"/>
      <geometry><cylinder radius="0.028" length="0.23"/></geometry>
    </collision>
  </link>
  <joint name="r_hand_joint" type="fixed">
    <parent link="r_forearm"/>
    <child link="r_hand"/>
    <origin xyz="-0.015 0 -0.23" rpy="0 0 0"/>
  </joint>
  <link name="r_hand"/>
  <joint name="LShSag" type="revolute">
    <parent link="torso"/>
    <child link="l_shoulder_sag"/>
    <origin xyz="-0.015 0.08 0.16" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.4034" upper="1.6581" effort="30" velocity="5"/>
  </joint>
  <link name="l_shoulder_sag">
    <inertial>
      <origin xyz="0.01 0.035 0" rpy="0 0 0"/>
      <mass value="0.57"/>
      <inertia ixx="0.000398357" ixy="1.74333e-05" ixz="0" iyy="0.000347393" iyz="0" izz="0.00040375"/>
    </inertial>
    <visual>
      <origin xyz="0 0.035 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.07 0.06"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.035 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.07 0.06"/></geometry>
    </collision>
  </link>
  <joint name="LShLat" type="revolute">
    <parent link="l_shoulder_sag"/>
    <child link="l_shoulder_lat"/>
    <origin xyz="0 0.075 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.31415" upper="2.094" effort="30" velocity="5"/>
  </joint>
  <link name="l_shoulder_lat">
    <inertial>
      <origin xyz="-0.004 0 -0.008" rpy="0 0 0"/>
      <mass value="0.78"/>
      <inertia ixx="0.000481" ixy="0" ixz="0" iyy="0.000481" iyz="0" izz="0.000325"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.07"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.07"/></geometry>
    </collision>
  </link>
  <joint name="LShYaw" type="revolute">
    <parent link="l_shoulder_lat"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0 -0.045" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="30" velocity="5"/>
  </joint>
  <link name="l_upper_arm">
    <inertial>
      <origin xyz="0.002 0.007 -0.06" rpy="0 0 0"/>
      <mass value="1.05"/>
      <inertia ixx="0.00193684" ixy="2.18136e-05" ixz="-0.000143611" iyy="0.00191823" iyz="0.000217409" izz="0.000519932"/>
    </inertial>
    <visual>
      <origin xyz="0.005 0 -0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.14"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.005 0 -0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="LElbj" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0.015 0 -0.135" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3562" upper="0" effort="25" velocity="5"/>
  </joint>
  <link name="l_forearm">
    <inertial>
      <origin xyz="-0.012 0 -0.1" rpy="0 -0.05 0"/>
      <mass value="1.25"/>
      <inertia ixx="0.00575542" ixy="0" ixz="0" iyy="0.00575542" iyz="0" izz="0.00049"/>
    </inertial>
    <visual>
      <origin xyz="-0.0125 0 -0.115" rpy="0 -0.05 0"/>
      <geometry><cylinder radius="0.028" length="0.23"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.0125 0 -0.115" rpy="0 -0.05 0"/>
      <geometry><cylinder radius="0.028" length="0.23"/></geometry>
    </collision>
  </link>
  <joint name="l_hand_joint" type="fixed">
    <parent link="l_forearm"/>
    <child link="l_hand"/>
    <origin xyz="-0.015 0 -0.23" rpy="0 0 0"/>
  </joint>
  <link name="l_hand"/>
  <joint name="RHipSag" type="revolute">
    <parent link="pelvis"/>
    <child link="r_hip_sag"/>
    <origin xyz="0 -0.025 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.9199" upper="0.7854" effort="55" velocity="4"/>
  </joint>
  <link name="r_hip_sag">
    <inertial>
      <origin xyz="0 -0.022 0" rpy="0 0 0"/>
      <mass value="0.89"/>
      <inertia ixx="0.000452417" ixy="0" ixz="8.38286e-21" iyy="0.000534" iyz="0" izz="0.000452417"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.022 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.05 0.06"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 -0.022 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.05 0.06"/></geometry>
    </collision>
  </link>
  <joint name="RHipLat" type="revolute">
    <parent link="r_hip_sag"/>
    <child link="r_hip_lat"/>
    <origin xyz="0 -0.047 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0472" upper="0.4363" effort="55" velocity="4"/>
  </joint>
  <link name="r_hip_lat">
    <inertial>
      <origin xyz="0.001 -0.015 -0.055" rpy="0 0 0"/>
      <mass value="1.02"/>
      <inertia ixx="0.001156" ixy="0" ixz="0" iyy="0.00115058" iyz="-5.40381e-05" izz="0.000617422"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.1"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.1"/></geometry>
    </collision>
  </link>
  <joint name="RHipYaw" type="revolute">
    <parent link="r_hip_lat"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8727" upper="0.8727" effort="55" velocity="4"/>
  </joint>
  <link name="r_thigh">
    <inertial>
      <origin xyz="0.001 -0.001 -0.07" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.00289217" ixy="-2.29614e-06" ixz="-4.58638e-05" iyy="0.00288971" iyz="-7.65149e-05" izz="0.00136521"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.125"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.125"/></geometry>
    </collision>
  </link>
  <joint name="RKneeSag" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.125" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1745" upper="1.9199" effort="55" velocity="4"/>
  </joint>
  <link name="r_shank">
    <inertial>
      <origin xyz="0.0025 -0.005 -0.085" rpy="0 0 0"/>
      <mass value="1.41"/>
      <inertia ixx="0.00513181" ixy="0" ixz="0" iyy="0.00507065" iyz="-0.00050728" izz="0.000924792"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="RAnkLat" type="revolute">
    <parent link="r_shank"/>
    <child link="r_ankle"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6109" upper="0.6109" effort="45" velocity="4"/>
  </joint>
  <link name="r_ankle">
    <inertial>
      <origin xyz="0.001 -0.001 0" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.000304167" ixy="0" ixz="0" iyy="0.000304167" iyz="0" izz="0.000304167"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.05"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.05"/></geometry>
    </collision>
  </link>
  <joint name="RAnkSag" type="revolute">
    <parent link="r_ankle"/>
    <child link="r_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2217" upper="1.2217" effort="45" velocity="4"/>
  </joint>
  <link name="r_foot">
    <inertial>
      <origin xyz="0.03 -0.005 -0.065" rpy="0 0 0"/>
      <mass value="0.67"/>
      <inertia ixx="0.000663685" ixy="0.000133002" ixz="0.000106679" iyy="0.002312" iyz="-8.55258e-06" izz="0.00278631"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.06"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.06"/></geometry>
    </collision>
  </link>
  <joint name="r_sole_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole"/>
    <origin xyz="0 0 -0.085" rpy="0 0 0"/>
  </joint>
  <link name="r_sole"/>
  <joint name="r_sole_front_left_joint" type="fixed">
    <parent link="r_sole"/>
    <child link="r_sole_front_left"/>
    <origin xyz="0.13 0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="r_sole_front_left"/>
  <joint name="r_sole_front_right_joint" type="fixed">
    <parent link="r_sole"/>
    <child link="r_sole_front_right"/>
    <origin xyz="0.13 -0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="r_sole_front_right"/>
  <joint name="r_sole_back_left_joint" type="fixed">
    <parent link="r_sole"/>
    <child link="r_sole_back_left"/>
    <origin xyz="-0.07 0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="r_sole_back_left"/>
  <joint name="r_sole_back_right_joint" type="fixed">
    <parent link="r_sole"/>
    <child link="r_sole_back_right"/>
    <origin xyz="-0.07 -0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="r_sole_back_right"/>
  <joint name="LHipSag" type="revolute">
    <parent link="pelvis"/>
    <child link="l_hip_sag"/>
    <origin xyz="0 0.025 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.9199" upper="0.7854" effort="55" velocity="4"/>
  </joint>
  <link name="l_hip_sag">
    <inertial>
      <origin xyz="0 0.022 0" rpy="0 0 0"/>
      <mass value="0.89"/>
      <inertia ixx="0.000452417" ixy="0" ixz="8.38286e-21" iyy="0.000534" iyz="0" izz="0.000452417"/>
    </inertial>
    <visual>
      <origin xyz="0 0.022 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.05 0.06"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.022 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.05 0.06"/></geometry>
    </collision>
  </link>
  <joint name="LHipLat" type="revolute">
    <parent link="l_hip_sag"/>
    <child link="l_hip_lat"/>
    <origin xyz="0 0.047 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4363" upper="1.0472" effort="55" velocity="4"/>
  </joint>
  <link name="l_hip_lat">
    <inertial>
      <origin xyz="0.001 0.015 -0.055" rpy="0 0 0"/>
      <mass value="1.02"/>
      <inertia ixx="0.001156" ixy="0" ixz="0" iyy="0.00115058" iyz="5.40381e-05" izz="0.000617422"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.1"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.1"/></geometry>
    </collision>
  </link>
  <joint name="LHipYaw" type="revolute">
    <parent link="l_hip_lat"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8727" upper="0.8727" effort="55" velocity="4"/>
  </joint>
  <link name="l_thigh">
    <inertial>
      <origin xyz="0.001 0.001 -0.07" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.00289217" ixy="2.29614e-06" ixz="-4.58638e-05" iyy="0.00288971" iyz="7.65149e-05" izz="0.00136521"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.125"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0625" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.125"/></geometry>
    </collision>
  </link>
  <joint name="LKneeSag" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.125" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1745" upper="1.9199" effort="55" velocity="4"/>
  </joint>
  <link name="l_shank">
    <inertial>
      <origin xyz="0.0025 0.005 -0.085" rpy="0 0 0"/>
      <mass value="1.41"/>
      <inertia ixx="0.00513181" ixy="0" ixz="0" iyy="0.00507065" iyz="0.00050728" izz="0.000924792"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="LAnkLat" type="revolute">
    <parent link="l_shank"/>
    <child link="l_ankle"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6109" upper="0.6109" effort="45" velocity="4"/>
  </joint>
  <link name="l_ankle">
    <inertial>
      <origin xyz="0.001 0.001 0" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.000304167" ixy="0" ixz="0" iyy="0.000304167" iyz="0" izz="0.000304167"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.05"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.05"/></geometry>
    </collision>
  </link>
  <joint name="LAnkSag" type="revolute">
    <parent link="l_ankle"/>
    <child link="l_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2217" upper="1.2217" effort="45" velocity="4"/>
  </joint>
  <link name="l_foot">
    <inertial>
      <origin xyz="0.03 0.005 -0.065" rpy="0 0 0"/>
      <mass value="0.67"/>
      <inertia ixx="0.000663685" ixy="-0.000133002" ixz="0.000106679" iyy="0.002312" iyz="8.55258e-06" izz="0.00278631"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.02"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.06"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.06"/></geometry>
    </collision>
  </link>
  <joint name="l_sole_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole"/>
    <origin xyz="0 0 -0.085" rpy="0 0 0"/>
  </joint>
  <link name="l_sole"/>
  <joint name="l_sole_front_left_joint" type="fixed">
    <parent link="l_sole"/>
    <child link="l_sole_front_left"/>
    <origin xyz="0.13 0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="l_sole_front_left"/>
  <joint name="l_sole_front_right_joint" type="fixed">
    <parent link="l_sole"/>
    <child link="l_sole_front_right"/>
    <origin xyz="0.13 -0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="l_sole_front_right"/>
  <joint name="l_sole_back_left_joint" type="fixed">
    <parent link="l_sole"/>
    <child link="l_sole_back_left"/>
    <origin xyz="-0.07 0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="l_sole_back_left"/>
  <joint name="l_sole_back_right_joint" type="fixed">
    <parent link="l_sole"/>
    <child link="l_sole_back_right"/>
    <origin xyz="-0.07 -0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="l_sole_back_right"/>
</robot>
