<?xml version='1.0' encoding='utf-8'?>
<robot name="floating_tree_b">
  <!-- Random tree for gendyn's floating-base references, written by tests/reference/floating.py (seeded). Licence: MIT OR Apache-2.0. -->
  <link name="base">
    <inertial>
      <origin xyz="0.045303 0.017886 0.084951" rpy="0.538246 -0.068387 -0.863862" />
      <mass value="2.119038" />
      <inertia ixx="0.042666" ixy="0.027179" ixz="0.015138" iyy="0.033517" iyz="0.018738" izz="0.064447" />
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="-0.098622 -0.124212 -0.004949" rpy="0.002461 1.059179 0.016530" />
      <mass value="1.549602" />
      <inertia ixx="0.138986" ixy="-0.077531" ixz="-0.048116" iyy="0.071158" iyz="0.033494" izz="0.106084" />
    </inertial>
  </link>
  <joint name="j1_revolute" type="revolute">
    <parent link="base" />
    <child link="link1" />
    <origin xyz="-0.296918 -0.052633 0.179104" rpy="-0.178911 -1.178658 2.745829" />
    <axis xyz="0.000000 0.000000 1.000000" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="-0.029921 0.162123 -0.021307" rpy="1.104977 1.900717 2.846343" />
      <mass value="0.764162" />
      <inertia ixx="0.024248" ixy="0.000332" ixz="-0.010132" iyy="0.032095" iyz="-0.002907" izz="0.047474" />
    </inertial>
  </link>
  <joint name="j2_revolute" type="revolute">
    <parent link="base" />
    <child link="link2" />
    <origin xyz="-0.120461 0.317738 -0.128363" rpy="-1.071872 2.882255 -1.836059" />
    <axis xyz="1.000000 0.000000 0.000000" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="-0.049015 0.015134 -0.198569" rpy="-0.304939 1.309311 -2.855847" />
      <mass value="1.694330" />
      <inertia ixx="0.046400" ixy="0.018980" ixz="0.007425" iyy="0.078516" iyz="0.010212" izz="0.012369" />
    </inertial>
  </link>
  <joint name="j3_floating" type="floating">
    <parent link="link2" />
    <child link="link3" />
    <origin xyz="0.409546 0.182946 0.121182" rpy="-1.235697 -0.721534 -0.588263" />
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.196201 -0.000150 -0.038092" rpy="-0.611209 3.125160 0.859811" />
      <mass value="1.045345" />
      <inertia ixx="0.213979" ixy="0.039505" ixz="0.078646" iyy="0.025145" iyz="0.028788" izz="0.071575" />
    </inertial>
  </link>
  <joint name="j4_planar" type="planar">
    <parent link="base" />
    <child link="link4" />
    <origin xyz="-0.077837 -0.203089 -0.390081" rpy="-0.847763 1.102801 0.616963" />
    <axis xyz="0 0 1" />
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="-0.125614 -0.068069 0.077287" rpy="0.399692 -2.398354 -1.113292" />
      <mass value="2.881936" />
      <inertia ixx="0.036835" ixy="0.044788" ixz="0.002550" iyy="0.137526" iyz="0.032818" izz="0.025925" />
    </inertial>
  </link>
  <joint name="j5_continuous" type="continuous">
    <parent link="link1" />
    <child link="link5" />
    <origin xyz="0.341607 -0.383572 -0.325648" rpy="-0.016285 1.067430 -0.903440" />
    <axis xyz="1.000000 0.000000 0.000000" />
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="-0.125707 -0.010475 -0.159582" rpy="0.616955 1.874219 -0.354174" />
      <mass value="1.919640" />
      <inertia ixx="0.097495" ixy="0.091960" ixz="-0.058972" iyy="0.166678" iyz="-0.102964" izz="0.077951" />
    </inertial>
  </link>
  <joint name="j6_revolute" type="revolute">
    <parent link="link3" />
    <child link="link6" />
    <origin xyz="-0.348973 -0.102155 -0.269759" rpy="-1.287241 -2.471279 -1.442810" />
    <axis xyz="0.000000 1.000000 0.000000" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0.159413 0.168261 -0.120964" rpy="-2.300861 -3.112366 0.803751" />
      <mass value="1.763965" />
      <inertia ixx="0.013475" ixy="0.009191" ixz="0.006738" iyy="0.072906" iyz="0.014445" izz="0.050142" />
    </inertial>
  </link>
  <joint name="j7_fixed" type="fixed">
    <parent link="link5" />
    <child link="link7" />
    <origin xyz="0.477976 -0.230556 -0.060776" rpy="0.732507 0.471001 2.528359" />
  </joint>
  <link name="link8">
    <inertial>
      <origin xyz="-0.157197 -0.096112 -0.059582" rpy="-1.319079 0.493941 0.955027" />
      <mass value="2.652136" />
      <inertia ixx="0.044547" ixy="0.051194" ixz="0.004017" iyy="0.091241" iyz="0.015404" izz="0.052513" />
    </inertial>
  </link>
  <joint name="j8_prismatic" type="prismatic">
    <parent link="link7" />
    <child link="link8" />
    <origin xyz="-0.310620 -0.186528 -0.309735" rpy="-2.606175 3.044596 -1.967415" />
    <axis xyz="-0.297394 0.750049 0.590748" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
  <link name="link9">
    <inertial>
      <origin xyz="-0.194715 -0.178908 -0.050095" rpy="2.713867 -3.023471 -1.617844" />
      <mass value="2.943718" />
      <inertia ixx="0.011667" ixy="0.001019" ixz="0.007029" iyy="0.307756" iyz="0.030969" izz="0.061143" />
    </inertial>
  </link>
  <joint name="j9_revolute" type="revolute">
    <parent link="link6" />
    <child link="link9" />
    <origin xyz="0.026572 0.143927 0.185030" rpy="0.234423 2.935363 2.751292" />
    <axis xyz="0.000000 0.000000 1.000000" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
</robot>