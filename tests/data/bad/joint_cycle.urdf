<?xml version="1.0"?>
<!-- Three links whose joints form a cycle: a -> b -> c -> a. -->
<robot name="cycle">
  <link name="base_link"/>
  <link name="link_b"/>
  <link name="tool0"/>
  <joint name="j_ab" type="revolute">
    <parent link="base_link"/><child link="link_b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j_bc" type="revolute">
    <parent link="link_b"/><child link="tool0"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j_ca" type="revolute">
    <parent link="tool0"/><child link="base_link"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
