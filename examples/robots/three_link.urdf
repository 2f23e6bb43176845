<?xml version="1.0"?>
<!-- A worked example of bringing your own robot (build-fmu.sh with the robot option): a 3-joint arm (base yaw, shoulder and elbow
     pitch), aluminium tubes of 0.4 m and 0.3 m with motors at the joints. Numbers are made up
     but consistent: each link is a uniform solid cylinder, I = m (3 r^2 + l^2) / 12 across and
     m r^2 / 2 along its axis. Effort limits are the drives' peak torques. -->
<robot name="three_link">
  <link name="base"/>
  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="2.0"/>
      <inertia ixx="0.0058" ixy="0" ixz="0" iyy="0.0058" iyz="0" izz="0.0081"/>
    </inertial>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.2 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0206" iyz="0" izz="0.0206"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0062" iyz="0" izz="0.0062"/>
    </inertial>
  </link>
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="turret"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="40" velocity="3"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="60" velocity="3"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="25" velocity="3"/>
  </joint>
</robot>
