<?xml version="1.0"?>
<!--
  Saffron biped: a generic humanoid designed for the Saffron project (it is not a model of
  any existing robot), for whole-body torque control and contact-simulation tests.
  About 1.6 m tall and 56.70 kg; 25 revolute joints, nv = 31 with the free-flyer root.

  License: Apache-2.0 (the Saffron project's license).

  Conventions
  - SI units (m, kg, kg m^2, rad, N m, rad/s). z up, x forward, y to the robot's left.
  - Root link `pelvis`, meant to be loaded with a free-flyer root.
  - Zero configuration: standing straight, legs vertical, feet flat and parallel, arms hanging.
    Every joint origin has rpy = 0, so every frame is aligned with the pelvis frame there.
  - Chains from the pelvis / torso:
      legs  hip_yaw (z), hip_roll (x), hip_pitch (y), knee (y), ankle_pitch (y), ankle_roll (x),
            then a fixed joint to `<side>_sole`
      waist waist_yaw (z): pelvis -> torso
      neck  neck_yaw (z), neck_pitch (y), then a fixed joint to `head`
      arms  shoulder_pitch (y), shoulder_roll (x), shoulder_yaw (z), elbow (y), wrist_yaw (z),
            then a fixed joint to `<side>_hand` (palm centre)
    Hip roll/pitch axes intersect, and so do ankle pitch/roll.
  - Dimensions: leg axes 0.18 m apart (y = +-0.09), thigh 0.40 m, shank 0.40 m, ankle axes
    0.08 m above the sole; the pelvis frame is 0.98 m above the soles in the zero configuration.
  - `<side>_sole` sits at the centre of the sole's bottom face (z up, x forward); the contact
    area is the 0.20 m x 0.12 m rectangle centred on it. Each ankle_roll link (the foot) carries
    a 0.20 x 0.12 x 0.03 m collision box whose bottom face lies on the sole frame. No other
    link has collision geometry.
  - Signs (right-hand rule about the joint axis): positive hip/knee/ankle/shoulder/elbow pitch
    swings the distal segment backward (so knee flexion is positive, hip and shoulder flexion
    and elbow flexion are negative, ankle plantarflexion is positive); positive roll moves the
    limb toward +y (abduction on the left side, adduction on the right), so roll and yaw
    limits of the right side mirror the left ones.
  - Inertias are those of solid boxes / cylinders of each link's size about the link's centre
    of mass (written in the <inertial> frame, axes aligned with the link frame).
  - Visuals are primitive shapes only; no meshes.
-->
<robot name="saffron_biped">
  <material name="grey">
    <color rgba="0.6 0.6 0.65 1"/>
  </material>
  <material name="dark">
    <color rgba="0.2 0.2 0.25 1"/>
  </material>

  <!-- ============================ trunk ============================ -->
  <!-- Root link (free-flyer). Frame 0.98 m above the soles in the zero configuration. -->
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.0546667" ixy="0" ixz="0" iyy="0.0266667" iyz="0" izz="0.0621333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.26 0.12"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="waist_yaw_joint" type="revolute">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="100" velocity="8"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="0.01 0 0.17" rpy="0 0 0"/>
      <mass value="12.5"/>
      <inertia ixx="0.214167" ixy="0" ixz="0" iyy="0.162083" iyz="0" izz="0.135417"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3 0.34"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="neck_yaw_joint" type="revolute">
    <parent link="torso"/>
    <child link="neck_yaw_link"/>
    <origin xyz="0 0 0.34" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="15" velocity="8"/>
  </joint>
  <link name="neck_yaw_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="8.958333e-05" ixy="0" ixz="0" iyy="8.958333e-05" iyz="0" izz="0.0001125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.04"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="neck_pitch_joint" type="revolute">
    <parent link="neck_yaw_link"/>
    <child link="neck_pitch_link"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.8" effort="15" velocity="8"/>
  </joint>
  <link name="neck_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.00013125" ixy="0" ixz="0" iyy="0.0001125" iyz="0" izz="0.00013125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="head_joint" type="fixed">
    <parent link="neck_pitch_link"/>
    <child link="head"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <!-- Head frame at the centre of the head box, fixed on the neck. -->
  <link name="head">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.0150667" ixy="0" ixz="0" iyy="0.0160333" iyz="0" izz="0.0140333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.14 0.16"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ============================ left leg ============================ -->
  <joint name="left_hip_yaw_joint" type="revolute">
    <parent link="pelvis"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="0 0.09 -0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.8" effort="150" velocity="12"/>
  </joint>
  <link name="left_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004625" ixy="0" ixz="0" iyy="0.0004625" iyz="0" izz="0.000625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.06"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="left_hip_roll_joint" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip_roll_link"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="0.8" effort="200" velocity="12"/>
  </joint>
  <link name="left_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.00116667" iyz="0" izz="0.00116667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="left_hip_pitch_joint" type="revolute">
    <parent link="left_hip_roll_link"/>
    <child link="left_hip_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="0.6" effort="250" velocity="12"/>
  </joint>
  <!-- left thigh -->
  <link name="left_hip_pitch_link">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0711667" ixy="0" ixz="0" iyy="0.0711667" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_knee_joint" type="revolute">
    <parent link="left_hip_pitch_link"/>
    <child link="left_knee_link"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="2.45" effort="250" velocity="12"/>
  </joint>
  <!-- left shank -->
  <link name="left_knee_link">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0415188" ixy="0" ixz="0" iyy="0.0415188" iyz="0" izz="0.0030375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_ankle_pitch_joint" type="revolute">
    <parent link="left_knee_link"/>
    <child link="left_ankle_pitch_link"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7" upper="0.9" effort="150" velocity="12"/>
  </joint>
  <link name="left_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000303333" ixy="0" ixz="0" iyy="0.00018" iyz="0" izz="0.000303333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="left_ankle_roll_joint" type="revolute">
    <parent link="left_ankle_pitch_link"/>
    <child link="left_ankle_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="0.4" effort="100" velocity="12"/>
  </joint>
  <!-- left foot; the collision box's bottom face is the sole plane (z = -0.08) -->
  <link name="left_ankle_roll_link">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.00436" iyz="0" izz="0.00544"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <geometry><box size="0.2 0.12 0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <geometry><box size="0.2 0.12 0.03"/></geometry>
    </collision>
  </link>
  <joint name="left_sole_joint" type="fixed">
    <parent link="left_ankle_roll_link"/>
    <child link="left_sole"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <!-- Centre of the sole's bottom face; contact area 0.20 x 0.12 m centred here. -->
  <link name="left_sole">
  </link>

  <!-- ============================ right leg ============================ -->
  <joint name="right_hip_yaw_joint" type="revolute">
    <parent link="pelvis"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="0 -0.09 -0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0.6" effort="150" velocity="12"/>
  </joint>
  <link name="right_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004625" ixy="0" ixz="0" iyy="0.0004625" iyz="0" izz="0.000625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.06"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="right_hip_roll_joint" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip_roll_link"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.4" effort="200" velocity="12"/>
  </joint>
  <link name="right_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.00116667" iyz="0" izz="0.00116667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="right_hip_pitch_joint" type="revolute">
    <parent link="right_hip_roll_link"/>
    <child link="right_hip_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="0.6" effort="250" velocity="12"/>
  </joint>
  <!-- right thigh -->
  <link name="right_hip_pitch_link">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0711667" ixy="0" ixz="0" iyy="0.0711667" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_knee_joint" type="revolute">
    <parent link="right_hip_pitch_link"/>
    <child link="right_knee_link"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="2.45" effort="250" velocity="12"/>
  </joint>
  <!-- right shank -->
  <link name="right_knee_link">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0415188" ixy="0" ixz="0" iyy="0.0415188" iyz="0" izz="0.0030375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_ankle_pitch_joint" type="revolute">
    <parent link="right_knee_link"/>
    <child link="right_ankle_pitch_link"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7" upper="0.9" effort="150" velocity="12"/>
  </joint>
  <link name="right_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000303333" ixy="0" ixz="0" iyy="0.00018" iyz="0" izz="0.000303333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="right_ankle_roll_joint" type="revolute">
    <parent link="right_ankle_pitch_link"/>
    <child link="right_ankle_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="0.4" effort="100" velocity="12"/>
  </joint>
  <!-- right foot; the collision box's bottom face is the sole plane (z = -0.08) -->
  <link name="right_ankle_roll_link">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.00436" iyz="0" izz="0.00544"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <geometry><box size="0.2 0.12 0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <geometry><box size="0.2 0.12 0.03"/></geometry>
    </collision>
  </link>
  <joint name="right_sole_joint" type="fixed">
    <parent link="right_ankle_roll_link"/>
    <child link="right_sole"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <!-- Centre of the sole's bottom face; contact area 0.20 x 0.12 m centred here. -->
  <link name="right_sole">
  </link>

  <!-- ============================ left arm ============================ -->
  <joint name="left_shoulder_pitch_joint" type="revolute">
    <parent link="torso"/>
    <child link="left_shoulder_pitch_link"/>
    <origin xyz="0 0.17 0.28" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="1" effort="70" velocity="10"/>
  </joint>
  <link name="left_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0.025 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.00035"/>
    </inertial>
    <visual>
      <origin xyz="0 0.025 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="left_shoulder_roll_joint" type="revolute">
    <parent link="left_shoulder_pitch_link"/>
    <child link="left_shoulder_roll_link"/>
    <origin xyz="0 0.05 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="2.6" effort="60" velocity="10"/>
  </joint>
  <link name="left_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.000466667" iyz="0" izz="0.000466667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="left_shoulder_yaw_joint" type="revolute">
    <parent link="left_shoulder_roll_link"/>
    <child link="left_shoulder_yaw_link"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="10"/>
  </joint>
  <!-- left upper arm -->
  <link name="left_shoulder_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00746667" ixy="0" ixz="0" iyy="0.00746667" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.2"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_elbow_joint" type="revolute">
    <parent link="left_shoulder_yaw_link"/>
    <child link="left_elbow_link"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="0.05" effort="40" velocity="10"/>
  </joint>
  <!-- left forearm -->
  <link name="left_elbow_link">
    <inertial>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0052075" ixy="0" ixz="0" iyy="0.0052075" iyz="0" izz="0.000735"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.22"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_wrist_yaw_joint" type="revolute">
    <parent link="left_elbow_link"/>
    <child link="left_wrist_yaw_link"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="15" velocity="8"/>
  </joint>
  <link name="left_wrist_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="8.958333e-05" ixy="0" ixz="0" iyy="8.958333e-05" iyz="0" izz="0.0001125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.04"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="left_hand_joint" type="fixed">
    <parent link="left_wrist_yaw_link"/>
    <child link="left_hand"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <!-- left hand; frame at the palm centre -->
  <link name="left_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000454167" ixy="0" ixz="0" iyy="0.000683333" iyz="0" izz="0.000304167"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.03 0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ============================ right arm ============================ -->
  <joint name="right_shoulder_pitch_joint" type="revolute">
    <parent link="torso"/>
    <child link="right_shoulder_pitch_link"/>
    <origin xyz="0 -0.17 0.28" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="1" effort="70" velocity="10"/>
  </joint>
  <link name="right_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 -0.025 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.00035"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.025 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="right_shoulder_roll_joint" type="revolute">
    <parent link="right_shoulder_pitch_link"/>
    <child link="right_shoulder_roll_link"/>
    <origin xyz="0 -0.05 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.6" upper="0.3" effort="60" velocity="10"/>
  </joint>
  <link name="right_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.000466667" iyz="0" izz="0.000466667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="right_shoulder_yaw_joint" type="revolute">
    <parent link="right_shoulder_roll_link"/>
    <child link="right_shoulder_yaw_link"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="10"/>
  </joint>
  <!-- right upper arm -->
  <link name="right_shoulder_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00746667" ixy="0" ixz="0" iyy="0.00746667" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.2"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_elbow_joint" type="revolute">
    <parent link="right_shoulder_yaw_link"/>
    <child link="right_elbow_link"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="0.05" effort="40" velocity="10"/>
  </joint>
  <!-- right forearm -->
  <link name="right_elbow_link">
    <inertial>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0052075" ixy="0" ixz="0" iyy="0.0052075" iyz="0" izz="0.000735"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.22"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_wrist_yaw_joint" type="revolute">
    <parent link="right_elbow_link"/>
    <child link="right_wrist_yaw_link"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="15" velocity="8"/>
  </joint>
  <link name="right_wrist_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="8.958333e-05" ixy="0" ixz="0" iyy="8.958333e-05" iyz="0" izz="0.0001125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.04"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="right_hand_joint" type="fixed">
    <parent link="right_wrist_yaw_link"/>
    <child link="right_hand"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <!-- right hand; frame at the palm centre -->
  <link name="right_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000454167" ixy="0" ixz="0" iyy="0.000683333" iyz="0" izz="0.000304167"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.03 0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
</robot>
