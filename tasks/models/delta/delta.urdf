<?xml version="1.0"?>
<!--
  delta.urdf: a generic three-legged parallel delta robot (Clavel's delta, in the style of
  the ABB IRB 360 FlexPicker), modelled for the reactdsl DELTA benchmark.

  Dimensions (m) are illustrative, in the proportions of the IRB 360-1/800 class; they are
  not manufacturer data:
    base radius       R = 0.20   (robot axis to each shoulder axis)
    upper arm length  L = 0.35   (shoulder axis to elbow)
    forearm length    l = 0.80   (elbow to platform joint; the real parallelogram rod length)
    platform radius   r = 0.06   (platform centre to each forearm joint)
    tool              0.115 from the platform centre to the suction cup face
  Legs i = 1, 2, 3 stand at azimuth 0, 120, 240 deg about the base z axis. The base frame's
  z axis points up; the robot hangs below it. With the base mounted 1.2 m above the floor
  the working plane z = -0.805 (base frame) has a reachable disc of about 0.44 m radius.

  URDF only describes trees, so the closed chains are cut open:
    - every leg is: shoulder_i (actuated, revolute about the tangent axis y_i, positive =
      upper arm down) -> upper_arm_i -> elbow_i_pitch (passive, about y_i) -> elbow_i_yaw
      (passive, about the forearm's x) -> forearm_i (one rod standing in for the real
      parallelogram, along its -z) -> forearm_i_tip (fixed frame at the rod's end);
    - the platform hangs on leg 1: forearm_1_tip -> wrist_x -> wrist_y -> wrist_z (a passive
      spherical joint as three revolutes) -> platform;
    - legs 2 and 3 end in forearm_2_tip / forearm_3_tip, which the task file joins to the
      platform points platform_j2 / platform_j3 with point loop closures.
  The parallelograms that keep a real delta's platform level are not in this tree; the task
  file keeps the platform level with an orientation constraint (see tasks/delta.yaml).
  At q = 0 every frame is aligned with the base; the task's start.q gives a closed, level
  configuration.

  The tool axis tool_rot (continuous, about the platform's vertical z axis) turns the suction cup; the
  gripper frame suction_cup has its z axis pointing down, out of the cup.
  Collision geometry: primitives only (boxes and cylinders), no meshes.
-->
<robot name="delta">
  <!-- fixed base plate; its origin is the robot axis at shoulder height -->
  <link name="base_link">
    <inertial>
      <mass value="5.0"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.26" length="0.04"/></geometry>
    </collision>
  </link>

  <!-- ===== leg 1: azimuth 0 deg ===== -->
  <!-- actuated: upper arm 1 along its x (radial), positive = down -->
  <joint name="shoulder_1" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm_1"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="-0.6" upper="1.4" velocity="3.0"/>
  </joint>
  <link name="upper_arm_1">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.35 0.05 0.05"/></geometry>
    </collision>
  </link>
  <!-- passive, parallel to the shoulder axis -->
  <joint name="elbow_1_pitch" type="revolute">
    <parent link="upper_arm_1"/>
    <child link="elbow_1"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="-1.5" upper="1.5" velocity="10.0"/>
  </joint>
  <link name="elbow_1">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <!-- passive, swings the forearm sideways -->
  <joint name="elbow_1_yaw" type="revolute">
    <parent link="elbow_1"/>
    <child link="forearm_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="100" lower="-0.8" upper="0.8" velocity="10.0"/>
  </joint>
  <link name="forearm_1">
    <inertial>
      <mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.4" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.8"/></geometry>
    </collision>
  </link>
  <joint name="forearm_1_tip_joint" type="fixed">
    <parent link="forearm_1"/>
    <child link="forearm_1_tip"/>
    <origin xyz="0 0 -0.8" rpy="0 0 0"/>
  </joint>
  <link name="forearm_1_tip">
  </link>

  <!-- ===== leg 2: azimuth 120 deg ===== -->
  <!-- actuated: upper arm 2 along its x (radial), positive = down -->
  <joint name="shoulder_2" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm_2"/>
    <origin xyz="-0.1 0.173205 0" rpy="0 0 2.0944"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="-0.6" upper="1.4" velocity="3.0"/>
  </joint>
  <link name="upper_arm_2">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.35 0.05 0.05"/></geometry>
    </collision>
  </link>
  <!-- passive, parallel to the shoulder axis -->
  <joint name="elbow_2_pitch" type="revolute">
    <parent link="upper_arm_2"/>
    <child link="elbow_2"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="-1.5" upper="1.5" velocity="10.0"/>
  </joint>
  <link name="elbow_2">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <!-- passive, swings the forearm sideways -->
  <joint name="elbow_2_yaw" type="revolute">
    <parent link="elbow_2"/>
    <child link="forearm_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="100" lower="-0.8" upper="0.8" velocity="10.0"/>
  </joint>
  <link name="forearm_2">
    <inertial>
      <mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.4" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.8"/></geometry>
    </collision>
  </link>
  <joint name="forearm_2_tip_joint" type="fixed">
    <parent link="forearm_2"/>
    <child link="forearm_2_tip"/>
    <origin xyz="0 0 -0.8" rpy="0 0 0"/>
  </joint>
  <link name="forearm_2_tip">
  </link>

  <!-- ===== leg 3: azimuth 240 deg ===== -->
  <!-- actuated: upper arm 3 along its x (radial), positive = down -->
  <joint name="shoulder_3" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm_3"/>
    <origin xyz="-0.1 -0.173205 0" rpy="0 0 4.18879"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="-0.6" upper="1.4" velocity="3.0"/>
  </joint>
  <link name="upper_arm_3">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.35 0.05 0.05"/></geometry>
    </collision>
  </link>
  <!-- passive, parallel to the shoulder axis -->
  <joint name="elbow_3_pitch" type="revolute">
    <parent link="upper_arm_3"/>
    <child link="elbow_3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="-1.5" upper="1.5" velocity="10.0"/>
  </joint>
  <link name="elbow_3">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <!-- passive, swings the forearm sideways -->
  <joint name="elbow_3_yaw" type="revolute">
    <parent link="elbow_3"/>
    <child link="forearm_3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="100" lower="-0.8" upper="0.8" velocity="10.0"/>
  </joint>
  <link name="forearm_3">
    <inertial>
      <mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.4" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.8"/></geometry>
    </collision>
  </link>
  <joint name="forearm_3_tip_joint" type="fixed">
    <parent link="forearm_3"/>
    <child link="forearm_3_tip"/>
    <origin xyz="0 0 -0.8" rpy="0 0 0"/>
  </joint>
  <link name="forearm_3_tip">
  </link>

  <!-- ===== platform, hung on leg 1 through a passive spherical wrist ===== -->
  <!-- passive -->
  <joint name="wrist_x" type="revolute">
    <parent link="forearm_1_tip"/>
    <child link="wrist_a"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="100" lower="-1.5" upper="1.5" velocity="10.0"/>
  </joint>
  <link name="wrist_a">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <!-- passive -->
  <joint name="wrist_y" type="revolute">
    <parent link="wrist_a"/>
    <child link="wrist_b"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="-1.5" upper="1.5" velocity="10.0"/>
  </joint>
  <link name="wrist_b">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <!-- passive -->
  <joint name="wrist_z" type="revolute">
    <parent link="wrist_b"/>
    <child link="wrist_c"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" lower="-1.5" upper="1.5" velocity="10.0"/>
  </joint>
  <link name="wrist_c">
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <!-- leg 1's joint sits at (r, 0, 0) on the platform -->
  <joint name="platform_joint" type="fixed">
    <parent link="wrist_c"/>
    <child link="platform"/>
    <origin xyz="-0.06 0 0" rpy="0 0 0"/>
  </joint>
  <link name="platform">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.03"/></geometry>
    </collision>
  </link>
  <!-- where forearm 1 meets the platform -->
  <joint name="platform_j1_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_j1"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_j1">
  </link>
  <!-- where forearm 2 meets the platform (loop closure target) -->
  <joint name="platform_j2_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_j2"/>
    <origin xyz="-0.03 0.0519615 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_j2">
  </link>
  <!-- where forearm 3 meets the platform (loop closure target) -->
  <joint name="platform_j3_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_j3"/>
    <origin xyz="-0.03 -0.0519615 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_j3">
  </link>

  <!-- ===== tool: a continuous fourth axis and a suction cup ===== -->
  <!-- actuated in the real robot (telescopic shaft); turns the cup -->
  <joint name="tool_rot" type="continuous">
    <parent link="platform"/>
    <child link="tool"/>
    <origin xyz="0 0 -0.015" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" velocity="6.0"/>
  </joint>
  <link name="tool">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
    </collision>
  </link>
  <!-- gripper frame: on the cup face, z pointing down out of the cup -->
  <joint name="suction_cup_joint" type="fixed">
    <parent link="tool"/>
    <child link="suction_cup"/>
    <origin xyz="0 0 -0.1" rpy="3.14159265 0 0"/>
  </joint>
  <link name="suction_cup">
  </link>
</robot>
