<?xml version="1.0"?>
<!--
  duet robot model: Universal Robots UR5 (CB series) with primitive collision geometry.
  Kinematics (links, joints, origins, axes, limits): copied verbatim from the project's reference transcription
  (shared/reference/robots/ur5.urdf) of ros-industrial/universal_robot ur_description (ur_macro.xacro,
  config/ur5/default_kinematics.yaml, config/ur5/joint_limits.yaml). License of the source: BSD-3-Clause.
  Collision geometry: capsule envelopes (cylinder + end spheres, several <collision> elements per link), sized from
  the collision-sphere model KavrakiLab/vamp resources/ur5/ur5_spherized.urdf (Apache-2.0) as converted into these
  link frames (shared/reference/robots/spheres_ur5.yml); exception: base_link is a cylinder r 0.08 over
  z in [0.001, 0.086] instead of the source's sphere at the base origin (which would dip 8 cm below the mounting
  surface). Every <collision> origin is in the frame of its link.
  Chain: base_link -> tool0 (6 revolute joints, +-2pi except elbow +-pi). No acceleration limits in URDF
  (see robots/setups/dual_ur5.json). See docs/robots.md.
-->
<robot name="ur5">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.0435" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.085"/>
      </geometry>
    </collision>
  </link>
  <link name="base_link_inertia"/>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="-0.21 0 0.13585" rpy="0 1.570796 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.42"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.13585" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.42 0 0.13585" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <origin xyz="0 0 0.01615" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.19 0 0.01615" rpy="0 1.570796 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.38"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.38 0 0.01615" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0 -0.003" rpy="1.570796 0 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.06"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.03 -0.003" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.04"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.03 -0.003" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 -0.00465" rpy="1.570796 0 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.06"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.03 -0.00465" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.04"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0.03 -0.00465" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0 -0.0223" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.04"/>
      </geometry>
    </collision>
  </link>
  <link name="base"/>
  <link name="flange"/>
  <link name="tool0"/>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0.10915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.09465 -1.941303950897609e-11" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.0823 -1.688001216681175e-11" rpy="1.570796326589793 3.141592653589793 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
</robot>
