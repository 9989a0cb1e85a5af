<?xml version="1.0"?>
<!--
  duet robot model: KUKA LBR iiwa 14 R820 with primitive collision geometry.
  Kinematics and links 0-5 collision cylinders: copied verbatim from Drake's iiwa14_primitive_collision.urdf
  (RobotLocomotion/drake manipulation/models/iiwa_description/urdf/, commit 0b6a9c3; BSD-3-Clause, Drake
  LICENSE.TXT; model originally from SalvoVirga/iiwa_stack, BSD-2/BSD-3). Joints identical to iiwa14_convex.urdf.
  Links 6 and 7 use collision MESHES in Drake's file (not available here); they are replaced by the single spheres
  of Drake's iiwa14_spheres_collision.urdf (same licence; shared/reference/robots/spheres_iiwa14_sparse.yml).
  Removed: visual/inertial, self_collision_checking, drake:* attributes, gazebo/transmission blocks.
  This model is cruder than the convex hulls: the iiwa shelves key configurations bottom and top are in collision
  with it (use iiwa14_convex.urdf for that benchmark).
  Chain: base -> iiwa_link_7.
-->
<robot name="iiwa14">
  <link name="base"/>
  <link name="iiwa_link_0">
    <collision>
      <origin xyz="-0.015 0 0.07" rpy="0 0 0"/>
      <geometry>
        <cylinder length="0.17" radius="0.139"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_1">
    <collision>
      <origin xyz="0 -0.014 0.14" rpy="0 0 0"/>
      <geometry>
        <cylinder length="0.29" radius="0.101"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_2">
    <collision>
      <origin xyz="0 0.056 0.035" rpy="1.570796326794897 0 0"/>
      <geometry>
        <cylinder length="0.29" radius="0.101"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_3">
    <collision>
      <origin xyz="0 0.025 0.137" rpy="0 0 0"/>
      <geometry>
        <cylinder length="0.29" radius="0.092"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_4">
    <collision>
      <origin xyz="0 0.056 0.025" rpy="1.570796326794897 0 0"/>
      <geometry>
        <cylinder length="0.25" radius="0.092"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_5">
    <collision>
      <origin xyz="0 0.03 0.13" rpy="-0.3 0 0"/>
      <geometry>
        <cylinder length="0.29" radius="0.07"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_6">
    <collision>
      <origin xyz="0 -0.016236 0.007482" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.063418"/>
      </geometry>
    </collision>
  </link>
  <link name="iiwa_link_7">
    <collision>
      <origin xyz="0 -0.00126 -0.001625" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.052857"/>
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
