<?xml version="1.0"?>
<!-- A vertical one-legged hopper (Raibert's classic, reduced to its vertical bounce): a body
     of M = 10 kg (a point at the hip) on a telescopic leg with a foot of m_f = 1 kg at its
     end. Base: prismatic body_x, body_z at the hip (no base rotation: the leg stays
     vertical); the leg's prismatic joint 'leg' is its length l (m), positive downward, so
     the foot is at z_body - l. The leg's force (N) comes from the controller
     (hopper_controller.py): a spring with a thrust in stance, a spring-damper in flight. -->
<robot name="hopper">
  <link name="world"/>
  <link name="slider_x">
    <inertial><origin xyz="0 0 0"/><mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <link name="body">
    <inertial><origin xyz="0 0 0"/><mass value="10"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><sphere radius="0.08"/></geometry></visual>
  </link>
  <link name="foot">
    <inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 0.5"/><geometry><cylinder radius="0.015" length="1.0"/></geometry></visual>
  </link>
  <link name="toe"/>
  <joint name="body_x" type="prismatic">
    <parent link="world"/><child link="slider_x"/><axis xyz="1 0 0"/>
    <limit lower="-1000" upper="1000" effort="0" velocity="100"/>
  </joint>
  <joint name="body_z" type="prismatic">
    <parent link="slider_x"/><child link="body"/><axis xyz="0 0 1"/>
    <limit lower="-1000" upper="1000" effort="0" velocity="100"/>
  </joint>
  <joint name="leg" type="prismatic">
    <parent link="body"/><child link="foot"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="2" effort="1000" velocity="100"/>
  </joint>
  <joint name="toe_fixed" type="fixed">
    <parent link="foot"/><child link="toe"/><origin xyz="0 0 0"/>
  </joint>
</robot>
