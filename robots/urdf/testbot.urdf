<?xml version="1.0"?>
<!-- gendyn test robot: URDF edge cases in one tree. Written for gendyn (MIT OR Apache-2.0).
     - prismatic joint with a non-unit axis (slide), continuous joint (wrist), mimic joint (finger)
     - fixed joints mid-chain (carriage_to_mount, tool_joint), a massless TCP link (tool)
     - a branch whose document order differs from name order (zeta_aux before mount chain)
     - rotated inertial frames, rotated joint origins (rpy with pi/2), non-unit axes
     - joint elements listed out of tree order in the file -->
<robot name="testbot">
  <link name="world"/>
  <joint name="wrist" type="continuous">
    <parent link="upper"/>
    <child link="forearm"/>
    <origin xyz="0.0 0.35 0.02" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0.3 -0.4 1.2"/>
    <limit effort="12" velocity="4"/>
    <dynamics damping="0.02" friction="0.05"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="world"/>
    <child link="carriage"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="200" velocity="1.0"/>
    <dynamics damping="5.0" friction="1.0"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.02 -0.01 0.03" rpy="0.3 0.2 0.1"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/>
    </inertial>
  </link>
  <joint name="zeta_aux" type="revolute">
    <parent link="carriage"/>
    <child link="aux_link"/>
    <origin xyz="-0.1 0.05 0.0" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.0" upper="2.0" effort="5" velocity="2"/>
  </joint>
  <link name="aux_link">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="carriage_to_mount" type="fixed">
    <parent link="carriage"/>
    <child link="mount"/>
    <origin xyz="0.1 0 0.05" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="mount">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="mount"/>
    <child link="upper"/>
    <origin xyz="0 0 0.2" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 2"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="2.5"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0.0 0.15 0.01" rpy="-0.4 0.5 0.6"/>
      <mass value="1.5"/>
      <inertia ixx="0.012" ixy="-0.0005" ixz="0.0003" iyy="0.004" iyz="0.0002" izz="0.011"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.01 0.12 0.0" rpy="0.7 0 -0.3"/>
      <mass value="0.8"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0055"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="forearm"/>
    <child link="tool"/>
    <origin xyz="0 0.25 0" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="tool"/>
  <joint name="finger" type="prismatic">
    <parent link="tool"/>
    <child link="finger_link"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="zeta_aux" multiplier="0.01" offset="0.02"/>
  </joint>
  <link name="finger_link">
    <inertial>
      <origin xyz="0 0.01 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
