<?xml version="1.0"?>
<!-- A KR 210 R2700-2 written as a plain URDF for krlopt tests (not the vendor file).
     Zero joint values = the pose A = (0, -90, 90, 0, 0, 0); link frames are aligned with the base
     there (link_5 turned by Rx(90 deg)), so the inertials are the CAD set of robots/kr210-r2700-2.toml
     (base axes at that pose) moved to each joint origin. Mixed axis signs and a locked
     gripper joint with a 5 kg jaw exercise the side file mapping and the chain reduction. -->
<robot name="kr210_cad_plain">
  <link name="base_link">
    <inertial><origin xyz="0.0 0.0 0.2" rpy="0 0 0"/><mass value="200"/><inertia ixx="10" ixy="0" ixz="0" iyy="10" iyz="0" izz="10"/></inertial>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="-0.030103 0.00441 0.452213" rpy="0 0 0"/>
      <mass value="535.0"/>
      <inertia ixx="17.298" ixy="-2.711" ixz="1.672" iyy="32.671" iyz="-0.493" izz="29.447"/>
    </inertial>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.000979 -0.222585 0.449239" rpy="0 0 0"/>
      <mass value="696.3"/>
      <inertia ixx="138.135" ixy="-0.012" ixz="0.387" iyy="136.664" iyz="9.231" izz="11.838"/>
    </inertial>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.375894 -0.008126 0.113436" rpy="0 0 0"/>
      <mass value="361.6"/>
      <inertia ixx="3.031" ixy="-1.386" ixz="-0.045" iyy="30.03" iyz="-0.21" izz="29.693"/>
    </inertial>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="0.383185 0.004492 -1.7e-05" rpy="0 0 0"/>
      <mass value="39.676"/>
      <inertia ixx="0.099" ixy="-0.032" ixz="-0.001" iyy="0.701" iyz="-9.367e-06" izz="0.698"/>
    </inertial>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0.051767 -4.5e-05 -0.033833" rpy="0 0 0"/>
      <mass value="53.619"/>
      <inertia ixx="0.481" ixy="0.0" ixz="-0.118" iyy="0.675" iyz="0.0" izz="0.424"/>
    </inertial>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0.193222 -7e-06 5.1e-05" rpy="0 0 0"/>
      <mass value="4.528"/>
      <inertia ixx="0.011" ixy="5.143e-07" ixz="-2.003e-06" iyy="0.006" iyz="1.22e-07" izz="0.006"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.3" upper="6.3" effort="10000" velocity="4"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.33 0.0 0.645" rpy="0 0 0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-6.3" upper="6.3" effort="10000" velocity="4"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.0 0.0 1.15" rpy="0 0 0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit lower="-6.3" upper="6.3" effort="10000" velocity="4"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.67 0.0 0.115" rpy="0 0 0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit lower="-6.3" upper="6.3" effort="10000" velocity="4"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.55 0.0 0.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit lower="-6.3" upper="6.3" effort="10000" velocity="4"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-6.3" upper="6.3" effort="10000" velocity="4"/>
  </joint>
  <link name="flange"/>
  <joint name="link_6-flange" type="fixed">
    <parent link="link_6"/><child link="flange"/><origin xyz="0.215 0.0 0.0" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/><child link="tool0"/><origin xyz="0.0 0.0 0.0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="jaw">
    <inertial><origin xyz="0.0 0.0 0.1" rpy="0 0 0"/><mass value="5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
  <joint name="gripper_jaw" type="prismatic">
    <parent link="flange"/><child link="jaw"/><origin xyz="0.0 0.0 0.0" rpy="0 0 0"/><axis xyz="0.0 1.0 0.0"/>
    <limit lower="0" upper="0.05" effort="100" velocity="0.1"/>
  </joint>
</robot>
