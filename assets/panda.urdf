<?xml version="1.0"?>
<!--
  Franka Emika Panda with the robosuite 1.5.1 Panda gripper, as simulated by robosuite's Lift task
  (MuJoCo 3.3.7). Written for vtlift from published kinematic and inertial facts. Visual shapes are
  primitives (box, cylinder). Collision: the gripper housing and the fingers carry robosuite's own
  collision meshes as their convex hulls (assets/meshes/, see NOTICE.md there), the pads are boxes.

  Units: metres, kilograms, radians, N, N*m, s. Frames: each link frame is its joint frame (URDF);
  revolute axes are local z as in robosuite; the fingers slide along their local y.

  Dynamics carried by standard URDF: <dynamics damping=".." friction=".."/> is MuJoCo's joint damping
  (N*m*s/rad or N*s/m) and frictionloss (N*m or N). Fields URDF lacks live in the <vtlift> block at
  the end, read by vtlift's loader (sim/src/urdf.rs): joint armature (kg*m^2 or kg, added to the
  joint-space mass matrix as MuJoCo's `armature`), the finger position actuators, and per-link
  contact material (MuJoCo friction triple, solref, condim).

  Inertias are robosuite's coarse round numbers (not Franka's identified values).
-->
<robot name="panda">
  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1"/></material>
  <material name="dark"><color rgba="0.18 0.18 0.2 1"/></material>

  <!-- The root: welded to the world at the robot base pose given by the scene. -->
  <link name="base"/>
  <joint name="base_to_link0" type="fixed">
    <parent link="base"/><child link="panda_link0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="panda_link0">
    <inertial><origin xyz="0 0 0.05"/><mass value="4"/><inertia ixx="0.4" iyy="0.4" izz="0.4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="-0.02 0 0.08"/><geometry><cylinder radius="0.07" length="0.16"/></geometry><material name="white"/></visual>
  </link>

  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/><child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="80" velocity="2.175"/>
    <dynamics damping="0.1" friction="0.1"/>
  </joint>
  <link name="panda_link1">
    <inertial><origin xyz="0 0 -0.07"/><mass value="3"/><inertia ixx="0.3" iyy="0.3" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.1"/><geometry><cylinder radius="0.06" length="0.2"/></geometry><material name="white"/></visual>
  </link>

  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/><child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="80" velocity="2.175"/>
    <dynamics damping="0.1" friction="0.1"/>
  </joint>
  <link name="panda_link2">
    <inertial><origin xyz="0 -0.1 0"/><mass value="3"/><inertia ixx="0.3" iyy="0.3" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="dark"/></visual>
    <visual><origin xyz="0 -0.12 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.055" length="0.2"/></geometry><material name="white"/></visual>
  </link>

  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/><child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="80" velocity="2.175"/>
    <dynamics damping="0.1" friction="0.1"/>
  </joint>
  <link name="panda_link3">
    <inertial><origin xyz="0.04 0 -0.05"/><mass value="2"/><inertia ixx="0.2" iyy="0.2" izz="0.2" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.05"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.06 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry><material name="white"/></visual>
  </link>

  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/><child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="80" velocity="2.175"/>
    <dynamics damping="0.1" friction="0.1"/>
  </joint>
  <link name="panda_link4">
    <inertial><origin xyz="-0.04 0.05 0"/><mass value="2"/><inertia ixx="0.2" iyy="0.2" izz="0.2" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="dark"/></visual>
    <visual><origin xyz="-0.05 0.07 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.12"/></geometry><material name="white"/></visual>
  </link>

  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/><child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="80" velocity="2.61"/>
    <dynamics damping="0.1" friction="0.1"/>
  </joint>
  <link name="panda_link5">
    <inertial><origin xyz="0 0 -0.15"/><mass value="2"/><inertia ixx="0.2" iyy="0.2" izz="0.2" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.14"/><geometry><cylinder radius="0.05" length="0.24"/></geometry><material name="white"/></visual>
  </link>

  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/><child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
    <dynamics damping="0.01" friction="0.1"/>
  </joint>
  <link name="panda_link6">
    <inertial><origin xyz="0.06 0 0"/><mass value="1.5"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="dark"/></visual>
    <visual><origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.045" length="0.09"/></geometry><material name="white"/></visual>
  </link>

  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/><child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
    <dynamics damping="0.01" friction="0.1"/>
  </joint>
  <link name="panda_link7">
    <inertial><origin xyz="0 0 0.08"/><mass value="0.5"/><inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.045" length="0.1"/></geometry><material name="white"/></visual>
  </link>

  <!-- robosuite right_hand: -45 deg yaw (compiled quaternion 0.923785 0 0 -0.382911). -->
  <joint name="hand_joint" type="fixed">
    <parent link="panda_link7"/><child link="panda_hand"/>
    <origin xyz="0 0 0.1065" rpy="0 0 -0.7858910057229153"/>
  </joint>
  <link name="panda_hand">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>

  <!-- robosuite right_gripper: a further -90 deg yaw; its x axis is the closing axis. -->
  <joint name="gripper_joint" type="fixed">
    <parent link="panda_hand"/><child link="panda_gripper"/>
    <origin xyz="0 0 0" rpy="0 0 -1.5707963267948966"/>
  </joint>
  <link name="panda_gripper">
    <!-- principal axes rotated +90 deg about x (robosuite iquat 0.707107 0.707107 0 0) -->
    <inertial><origin xyz="0 0 0.17" rpy="1.5707963267948966 0 0"/><mass value="0.3"/><inertia ixx="0.09" iyy="0.07" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.028"/><geometry><box size="0.2 0.05 0.056"/></geometry><material name="white"/></visual>
    <!-- robosuite hand_collision: hand.stl's hull (102 vertices) turned +90 deg about z. -->
    <collision name="hand_hull"><origin xyz="0 0 0" rpy="0 0 1.5707963267948966"/><geometry><mesh filename="meshes/hand_hull.obj"/></geometry></collision>
  </link>

  <!-- The grip site (robosuite gripper0_right_grip_site): 0.097 m along the gripper z. Massless. -->
  <joint name="grip_site_joint" type="fixed">
    <parent link="panda_gripper"/><child link="grip_site"/>
    <origin xyz="0 0 0.097" rpy="0 0 0"/>
  </joint>
  <link name="grip_site"/>

  <joint name="finger_joint1" type="prismatic">
    <parent link="panda_gripper"/><child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0524" rpy="0 0 1.5707963267948966"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <dynamics damping="100" friction="1.0"/>
  </joint>
  <link name="panda_leftfinger">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.1"/><inertia ixx="0.01" iyy="0.01" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial>
    <!-- robosuite finger1_collision: finger.stl's hull (18 vertices); its inner face lies 0.4 mm
         behind the pad face and carries ~11% of a 20 N squeeze in MuJoCo. The visual is its
         bounding box. -->
    <visual><origin xyz="0 0.01314 0.027"/><geometry><box size="0.021 0.0265 0.0537"/></geometry><material name="grey"/></visual>
    <collision name="finger_hull"><origin xyz="0 0 0"/><geometry><mesh filename="meshes/finger_hull.obj"/></geometry></collision>
  </link>
  <joint name="leftfinger_tip_joint" type="fixed">
    <parent link="panda_leftfinger"/><child link="panda_leftfinger_tip"/>
    <origin xyz="0 0.0085 0.056"/>
  </joint>
  <link name="panda_leftfinger_tip">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 -0.005 -0.015"/><geometry><box size="0.016 0.008 0.016"/></geometry><material name="dark"/></visual>
    <collision name="pad"><origin xyz="0 -0.005 -0.015"/><geometry><box size="0.016 0.008 0.016"/></geometry></collision>
  </link>

  <joint name="finger_joint2" type="prismatic">
    <parent link="panda_gripper"/><child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0524" rpy="0 0 1.5707963267948966"/><axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" effort="20" velocity="0.2"/>
    <dynamics damping="100" friction="1.0"/>
  </joint>
  <link name="panda_rightfinger">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.1"/><inertia ixx="0.01" iyy="0.01" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial>
    <!-- robosuite finger2_collision: the same hull turned 180 deg about z. -->
    <visual><origin xyz="0 -0.01314 0.027"/><geometry><box size="0.021 0.0265 0.0537"/></geometry><material name="grey"/></visual>
    <collision name="finger_hull"><origin xyz="0 0 0" rpy="0 0 3.141592653589793"/><geometry><mesh filename="meshes/finger_hull.obj"/></geometry></collision>
  </link>
  <joint name="rightfinger_tip_joint" type="fixed">
    <parent link="panda_rightfinger"/><child link="panda_rightfinger_tip"/>
    <origin xyz="0 -0.0085 0.056"/>
  </joint>
  <link name="panda_rightfinger_tip">
    <inertial><origin xyz="0 0 0"/><mass value="0.01"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.005 -0.015"/><geometry><box size="0.016 0.008 0.016"/></geometry><material name="dark"/></visual>
    <collision name="pad"><origin xyz="0 0.005 -0.015"/><geometry><box size="0.016 0.008 0.016"/></geometry></collision>
  </link>

  <!-- vtlift extension: what URDF has no field for. Units as above. -->
  <vtlift>
    <!-- MuJoCo armature: robosuite's default 5/(i+1) on arm joint i; 1.0 on the fingers. -->
    <joint_armature joint="panda_joint1" value="5.0"/>
    <joint_armature joint="panda_joint2" value="2.5"/>
    <joint_armature joint="panda_joint3" value="1.6666666666666667"/>
    <joint_armature joint="panda_joint4" value="1.25"/>
    <joint_armature joint="panda_joint5" value="1.0"/>
    <joint_armature joint="panda_joint6" value="0.8333333333333334"/>
    <joint_armature joint="panda_joint7" value="0.7142857142857143"/>
    <joint_armature joint="finger_joint1" value="1.0"/>
    <joint_armature joint="finger_joint2" value="1.0"/>
    <!-- robosuite Panda gripper: MuJoCo position actuators, force = clip(kp (ctrl - q), +-cap). -->
    <position_actuator joint="finger_joint1" kp="1000" ctrl_lower="0" ctrl_upper="0.04"/>
    <position_actuator joint="finger_joint2" kp="1000" ctrl_lower="-0.04" ctrl_upper="0"/>
    <!-- Contact material per collision link: MuJoCo friction (slide, torsion, roll), solref
         (time constant s, damping ratio), condim. Study conditions overwrite the sliding
         coefficient of every finger geometry. -->
    <contact_material link="panda_gripper" friction="1 0.005 0.0001" solref="0.02 1" condim="3"/>
    <contact_material link="panda_leftfinger" friction="1 0.005 0.0001" solref="0.02 1" condim="4"/>
    <contact_material link="panda_rightfinger" friction="1 0.005 0.0001" solref="0.02 1" condim="4"/>
    <contact_material link="panda_leftfinger_tip" friction="2 0.05 0.0001" solref="0.01 0.5" condim="3"/>
    <contact_material link="panda_rightfinger_tip" friction="2 0.05 0.0001" solref="0.01 0.5" condim="3"/>
  </vtlift>
</robot>
