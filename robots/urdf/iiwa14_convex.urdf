<?xml version="1.0"?>
<!--
  duet robot model: KUKA LBR iiwa 14 R820 with the convex-hull collision meshes of the bimanual shelves benchmark.
  Kinematics (links, joints, origins, axes, position/velocity/effort limits, damping): copied verbatim from
  cohnt/constrained-bimanual-planning-example models/iiwa14_convex_decimated_collision.urdf (commit aca3cbd, MIT
  License, Copyright (c) 2025 Thomas Cohn; see ../meshes/iiwa14/LICENSE.md), itself derived from Drake's
  iiwa14_primitive_collision.urdf (RobotLocomotion/drake, BSD-3-Clause; originally SalvoVirga/iiwa_stack, BSD).
  Removed: visual/inertial elements, drake:* attributes/elements (acceleration limits 8.57 8.57 8.74 11.36 12.23 15.72
  15.72 rad/s^2 are in robots/setups/dual_iiwa14_shelves.json), drake:collision_filter_group (links 0-3 mutually
  ignored, links 4-7 mutually ignored: expressed as allowed_collisions in the setup file), gazebo/transmission blocks.
  Collision meshes: ../meshes/iiwa14/link_N_convex_decimated.obj (paths relative to this file), in each link's frame.
  NOTE: the decimated meshes are not exactly convex as stored: rebuild the convex hull of the vertices (or use a
  triangle BVH) before treating them as convex.
  Chain: base -> iiwa_link_7 (base = fixed parent of iiwa_link_0).
-->
<robot name="iiwa14">
  <link name="base"/>
  <link name="iiwa_link_0">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="../meshes/iiwa14/link_0_convex_decimated.obj"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_1">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="../meshes/iiwa14/link_1_convex_decimated.obj"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_2">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="../meshes/iiwa14/link_2_convex_decimated.obj"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_3">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="../meshes/iiwa14/link_3_convex_decimated.obj"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_4">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="../meshes/iiwa14/link_4_convex_decimated.obj"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_5">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="../meshes/iiwa14/link_5_convex_decimated.obj"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_6">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="../meshes/iiwa14/link_6_convex_decimated.obj"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_7">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="../meshes/iiwa14/link_7_convex_decimated.obj"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_ee_kuka"/>
  <link name="iiwa_link_ee"/>
  <joint name="iiwa_base_joint" type="fixed">
    <parent link="base"/>
    <child link="iiwa_link_0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="320" velocity="1.4835298641951802"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.570796326794897   0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="320" velocity="1.4835298641951802"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.570796326794897 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="176" velocity="1.7453292519943295"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="176" velocity="1.3089969389957472"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.570796326794897 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="110" velocity="2.2689280275926285"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="40" velocity="2.356194490192345"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.570796326794897 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619099" upper="3.05432619099" effort="40" velocity="2.356194490192345"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee_kuka"/>
    <origin xyz="0 0 0.045" rpy="3.141592653589793 3.141592653589793 3.141592653589793"/>
  </joint>
  <joint name="tool0_joint" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 -1.570796326794897 0"/>
  </joint>
</robot>
