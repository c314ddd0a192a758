<?xml version='1.0' encoding='utf-8'?>
<robot name="floating_tree_a">
  <!-- Random tree for gendyn's floating-base references, written by tests/reference/floating.py (seeded). Licence: MIT OR Apache-2.0. -->
  <link name="base">
    <inertial>
      <origin xyz="-0.034892 0.136012 0.197661" rpy="2.513643 0.569535 -2.796941" />
      <mass value="1.310640" />
      <inertia ixx="0.105025" ixy="-0.041247" ixz="-0.034427" iyy="0.028199" iyz="0.015759" izz="0.024814" />
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="-0.131313 0.107917 0.153280" rpy="1.843314 -1.303536 -1.272557" />
      <mass value="1.759536" />
      <inertia ixx="0.060150" ixy="0.033001" ixz="0.009798" iyy="0.056158" iyz="0.017698" izz="0.020676" />
    </inertial>
  </link>
  <joint name="j1_revolute" type="revolute">
    <parent link="base" />
    <child link="link1" />
    <origin xyz="0.247637 0.216661 -0.030726" rpy="-1.867334 0.177596 -1.597288" />
    <axis xyz="1.000000 0.000000 0.000000" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.198666 0.046458 -0.071057" rpy="-2.777271 1.769989 -1.180893" />
      <mass value="1.842214" />
      <inertia ixx="0.024661" ixy="-0.001689" ixz="-0.007372" iyy="0.089870" iyz="0.038502" izz="0.033536" />
    </inertial>
  </link>
  <joint name="j2_floating" type="floating">
    <parent link="link1" />
    <child link="link2" />
    <origin xyz="0.076362 -0.151693 0.264876" rpy="2.628418 1.570006 0.675629" />
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.109094 0.087094 0.088282" rpy="-0.897274 -2.011897 1.258579" />
      <mass value="1.776739" />
      <inertia ixx="0.021992" ixy="-0.005944" ixz="0.017587" iyy="0.036622" iyz="-0.031676" izz="0.060392" />
    </inertial>
  </link>
  <joint name="j3_revolute" type="revolute">
    <parent link="base" />
    <child link="link3" />
    <origin xyz="-0.090028 -0.387622 0.161049" rpy="1.612115 -0.625230 1.172170" />
    <axis xyz="-0.576987 -0.062461 0.814361" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.175081 0.174800 -0.153216" rpy="1.290633 0.832136 0.535540" />
      <mass value="1.789817" />
      <inertia ixx="0.182072" ixy="-0.116824" ixz="-0.009743" iyy="0.103228" iyz="0.002304" izz="0.025940" />
    </inertial>
  </link>
  <joint name="j4_planar" type="planar">
    <parent link="link2" />
    <child link="link4" />
    <origin xyz="-0.463597 -0.171644 0.168920" rpy="-3.128682 -1.657588 0.027186" />
    <axis xyz="0 0 1" />
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="-0.106251 0.152676 0.166412" rpy="-2.308030 -2.992486 -2.799150" />
      <mass value="0.789486" />
      <inertia ixx="0.070537" ixy="-0.018593" ixz="-0.047639" iyy="0.033944" iyz="0.025964" izz="0.056605" />
    </inertial>
  </link>
  <joint name="j5_prismatic" type="prismatic">
    <parent link="link3" />
    <child link="link5" />
    <origin xyz="0.202505 0.000578 -0.035129" rpy="-0.078172 0.807779 -0.535663" />
    <axis xyz="-0.783833 -0.587323 -0.201637" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.055373 -0.043457 0.196691" rpy="-2.736368 -0.116177 -2.621976" />
      <mass value="2.275402" />
      <inertia ixx="0.165728" ixy="0.013814" ixz="0.041897" iyy="0.055599" iyz="0.027553" izz="0.056512" />
    </inertial>
  </link>
  <joint name="j6_fixed" type="fixed">
    <parent link="link3" />
    <child link="link6" />
    <origin xyz="-0.167475 0.226583 -0.075646" rpy="-0.683062 1.570487 -2.954319" />
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="-0.147377 -0.086265 0.096033" rpy="1.958357 -0.825167 -1.907856" />
      <mass value="2.305648" />
      <inertia ixx="0.025393" ixy="-0.035751" ixz="-0.020953" iyy="0.142301" iyz="0.046681" izz="0.061766" />
    </inertial>
  </link>
  <joint name="j7_continuous" type="continuous">
    <parent link="link2" />
    <child link="link7" />
    <origin xyz="-0.074208 0.336608 0.177108" rpy="-2.429189 0.482798 -1.007558" />
    <axis xyz="1.000000 0.000000 0.000000" />
  </joint>
  <link name="link8">
    <inertial>
      <origin xyz="-0.134848 0.045696 0.086833" rpy="2.825670 -1.871515 0.781711" />
      <mass value="2.482722" />
      <inertia ixx="0.027391" ixy="0.012470" ixz="-0.004288" iyy="0.074142" iyz="-0.029180" izz="0.053831" />
    </inertial>
  </link>
  <joint name="j8_planar" type="planar">
    <parent link="link5" />
    <child link="link8" />
    <origin xyz="0.393170 -0.096329 -0.062947" rpy="0.219930 -0.938821 -2.279615" />
    <axis xyz="0 0 1" />
  </joint>
  <link name="link9">
    <inertial>
      <origin xyz="0.071769 -0.145445 -0.033618" rpy="-0.516655 1.555219 -2.076829" />
      <mass value="0.927786" />
      <inertia ixx="0.062021" ixy="-0.047149" ixz="0.019544" iyy="0.109283" iyz="0.012955" izz="0.092143" />
    </inertial>
  </link>
  <joint name="j9_revolute" type="revolute">
    <parent link="link5" />
    <child link="link9" />
    <origin xyz="0.183898 0.129797 0.232475" rpy="1.355400 -2.774452 -1.242509" />
    <axis xyz="1.000000 0.000000 0.000000" />
    <limit lower="-2.5" upper="2.5" effort="50" velocity="5" />
  </joint>
  <link name="link10">
    <inertial>
      <origin xyz="-0.129137 0.087334 -0.044823" rpy="-0.294516 2.622295 1.376847" />
      <mass value="1.619687" />
      <inertia ixx="0.093818" ixy="0.072609" ixz="-0.012354" iyy="0.077802" iyz="-0.011229" izz="0.019157" />
    </inertial>
  </link>
  <joint name="j10_floating" type="floating">
    <parent link="link5" />
    <child link="link10" />
    <origin xyz="-0.073453 0.257285 0.029687" rpy="-2.792854 0.033935 -2.694475" />
  </joint>
</robot>