<?xml version="1.0"?>
<!-- Planar three-link arm moving in the horizontal x-y plane (joints about z; gravity is
     normal to the plane). Uniform rods: link1 1.0 m, 2.0 kg; link2 0.8 m, 1.5 kg; link3
     0.6 m, 1.0 kg; a massless frame `tip` at the end of link3. Used with a knife-edge at the
     tip (nonholonomic) and, with the tip pinned to the ground, as a four-bar linkage.
     Written for gendyn (MIT OR Apache-2.0). -->
<robot name="planar3">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="60" velocity="3"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.166666666666667" iyz="0" izz="0.166666666666667"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="40" velocity="3"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.4 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.08"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.8 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="20" velocity="3"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.3 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.6 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
