<?xml version="1.0"?>
<!-- KUKA LBR iiwa 14 R820, kinematics only: the joints of ROS-Industrial kuka_experimental
     kuka_lbr_iiwa_support/urdf/lbr_iiwa_14_r820.urdf (Apache-2.0), as shipped in rtb-data 1.0,
     verbatim; visual, collision and inertial elements removed. Note the 0.43624 mm x offsets
     at joints a2 and a4 that the DH model (rg_core::chain::iiwa14) does not have, and the
     fixed side branch base_link -> base that the loader skips. -->
<robot name="kuka_lbr_iiwa_14_r820">
  <link name="base_link"/>
  <link name="link_1"/>
  <link name="link_2"/>
  <link name="link_3"/>
  <link name="link_4"/>
  <link name="link_5"/>
  <link name="link_6"/>
  <link name="link_7"/>
  <link name="tool0"/>
  <link name="base"/>
  <joint name="joint_a1" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" lower="-2.9668" upper="2.9668" velocity="1.4834"/>
  </joint>
  <joint name="joint_a2" type="revolute">
    <origin rpy="0 0 0" xyz="-0.00043624 0 0.36"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" lower="-2.0942" upper="2.0942" velocity="1.4834"/>
  </joint>
  <joint name="joint_a3" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" lower="-2.9668" upper="2.9668" velocity="1.7452"/>
  </joint>
  <joint name="joint_a4" type="revolute">
    <origin rpy="0 0 0" xyz="0.00043624 0 0.42"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="0 -1 0"/>
    <limit effort="0" lower="-2.0942" upper="2.0942" velocity="1.3089"/>
  </joint>
  <joint name="joint_a5" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" lower="-2.9668" upper="2.9668" velocity="2.2688"/>
  </joint>
  <joint name="joint_a6" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0.4"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" lower="-2.0942" upper="2.0942" velocity="2.356"/>
  </joint>
  <joint name="joint_a7" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="link_6"/>
    <child link="link_7"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" lower="-3.0541" upper="3.0541" velocity="2.356"/>
  </joint>
  <joint name="joint_a7-tool0" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.126"/>
    <parent link="link_7"/>
    <child link="tool0"/>
    <axis xyz="0 0 0"/>
  </joint>
  <joint name="base_link-base" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="base_link"/>
    <child link="base"/>
  </joint>
</robot>
