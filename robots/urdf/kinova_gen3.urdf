<?xml version="1.0"?>
<!--
  duet robot model: Kinova Gen3 7-DoF (no gripper) with primitive collision geometry.
  Kinematics (links, joints, origins incl. the rounded 3.1416 / 1.5708 angles, axes, limits): copied verbatim from the
  project's reference transcription (shared/reference/robots/kinova_gen3.urdf) of Kinovarobotics/ros_kortex
  kortex_description/arms/gen3/7dof/urdf/gen3_macro.xacro. License of the source: BSD-3-Clause (Copyright (c) 2018,
  Kinova inc.). Joints 1,3,5,7 continuous; 2,4,6 revolute.
  Collision geometry (this project's own sizing, see docs/robots.md): per link one cylinder from the link origin to the
  next joint origin plus a sphere on that joint, radii 0.055 (base, shoulder, half_arm_1), 0.05 (half_arm_2,
  forearm), 0.045 (spherical wrists), 0.04 (bracelet). Every <collision> origin is in the frame of its link.
  Chain: base_link -> end_effector_link. Acceleration limits: robots/setups/dual_gen3.json.
-->
<robot name="kinova_gen3">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.078215" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.055" length="0.15643"/>
      </geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0.002687 -0.06419" rpy="-3.099749 0 0"/>
      <geometry>
        <cylinder radius="0.055" length="0.128492"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.005375 -0.12838" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.055"/>
      </geometry>
    </collision>
  </link>
  <link name="half_arm_1_link">
    <collision>
      <origin xyz="0 -0.10519 -0.003187" rpy="1.601089 0 0"/>
      <geometry>
        <cylinder radius="0.055" length="0.210477"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.21038 -0.006375" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.055"/>
      </geometry>
    </collision>
  </link>
  <link name="half_arm_2_link">
    <collision>
      <origin xyz="0 0.003187 -0.10519" rpy="-3.1113 0 0"/>
      <geometry>
        <cylinder radius="0.05" length="0.210477"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.006375 -0.21038" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <origin xyz="0 -0.104215 -0.003187" rpy="1.601373 0 0"/>
      <geometry>
        <cylinder radius="0.05" length="0.208527"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.20843 -0.006375" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.05"/>
      </geometry>
    </collision>
  </link>
  <link name="spherical_wrist_1_link">
    <collision>
      <origin xyz="0 0.000088 -0.052965" rpy="-3.13994 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.10593"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.000175 -0.10593" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.045"/>
      </geometry>
    </collision>
  </link>
  <link name="spherical_wrist_2_link">
    <collision>
      <origin xyz="0 -0.052965 -0.000088" rpy="1.572449 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.10593"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.10593 -0.000175" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.045"/>
      </geometry>
    </collision>
  </link>
  <link name="bracelet_link">
    <collision>
      <origin xyz="0 0 -0.030763" rpy="-3.141593 0 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.061525"/>
      </geometry>
    </collision>
  </link>
  <link name="end_effector_link"/>
  <link name="tool_frame"/>
  <joint name="joint_1" type="continuous">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.15643" rpy="3.1416 2.7629E-18 -4.9305E-36"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="half_arm_1_link"/>
    <origin xyz="0 0.005375 -0.12838" rpy="1.5708 2.1343E-17 -1.1102E-16"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.24" upper="2.24" effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_3" type="continuous">
    <parent link="half_arm_1_link"/>
    <child link="half_arm_2_link"/>
    <origin xyz="0 -0.21038 -0.006375" rpy="-1.5708 1.2326E-32 -2.9122E-16"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="half_arm_2_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 0.006375 -0.21038" rpy="1.5708 -6.6954E-17 -1.6653E-16"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.57" upper="2.57" effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_5" type="continuous">
    <parent link="forearm_link"/>
    <child link="spherical_wrist_1_link"/>
    <origin xyz="0 -0.20843 -0.006375" rpy="-1.5708 2.2204E-16 -6.373E-17"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="spherical_wrist_1_link"/>
    <child link="spherical_wrist_2_link"/>
    <origin xyz="0 0.00017505 -0.10593" rpy="1.5708 9.2076E-28 -8.2157E-15"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.09" effort="9" velocity="1.2218"/>
  </joint>
  <joint name="joint_7" type="continuous">
    <parent link="spherical_wrist_2_link"/>
    <child link="bracelet_link"/>
    <origin xyz="0 -0.10593 -0.00017505" rpy="-1.5708 -5.5511E-17 9.6396E-17"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <joint name="end_effector" type="fixed">
    <parent link="bracelet_link"/>
    <child link="end_effector_link"/>
    <origin xyz="0 0 -0.0615250000000001" rpy="3.14159265358979 1.09937075168372E-32 0"/>
  </joint>
  <joint name="tool_frame_joint" type="fixed">
    <parent link="end_effector_link"/>
    <child link="tool_frame"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
