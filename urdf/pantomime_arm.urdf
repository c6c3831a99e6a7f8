<?xml version="1.0"?>
<!--
  PANTOMIME bundled default arm: a life-size plastic skeleton's right arm.
  SI units throughout: lengths [m], masses [kg], inertias [kg m^2] about the link's
  centre of mass in the link frame, angles [rad], damping [N m s/rad].

  Frames (docs/frames.md): `torso` is the seed's inertial frame i (x up, y to the
  skeleton's right, z forward, origin at the shoulder centre). The spherical shoulder is
  written as three revolute joints about z, x, z with one common origin (the seed's Euler
  angles phi, theta1, psi, Appendix A A1-A3) joined by massless links; pantomime.load_arm
  turns them into one Pinocchio JointModelSpherical. `humerus_t` is the seed's t frame;
  `upper_arm` is the seed's u frame (A4: x_u along the humerus, towards the elbow);
  `forearm` is the f frame (A5-A6: elbow at x_u = l1, theta2 about z_u).

  Sources ([S] sourced, [E] estimate that calibration replaces) refer to
  ../shared/reference/ (anthropometry.md). Servo masses are NOT here: they are in
  muscles.toml, beside each servo, and added to the link that carries them at load time.
-->
<robot name="pantomime_arm">

  <link name="torso">
    <!-- Fixed to the bench or the aircraft; its inertia never enters the dynamics. -->
    <inertial>
      <origin xyz="-0.25 -0.18 0" rpy="0 0 0"/>
      <mass value="3.0"/>  <!-- [E] stand and plastic torso -->
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
    <visual>
      <origin xyz="-0.22 -0.18 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.50 0.30 0.16"/></geometry>  <!-- [E] rib cage, for the viewer -->
      <material name="bone"><color rgba="0.93 0.90 0.82 0.6"/></material>
    </visual>
  </link>

  <!-- Shoulder: spherical, as z-x-z Euler rotations about the shoulder centre. -->
  <joint name="shoulder_phi" type="revolute">
    <parent link="torso"/>
    <child link="shoulder_phi_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- The bone stops of the shoulder are a cone and a twist range in muscles.toml;
         these Euler-angle limits only bound the angle values. -->
    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="100"/>
    <dynamics damping="0.0" friction="0.0"/>  <!-- not read: 0 or shoulder_psi's value (see there) -->
  </joint>
  <link name="shoulder_phi_link"/>

  <joint name="shoulder_theta1" type="revolute">
    <parent link="shoulder_phi_link"/>
    <child link="shoulder_theta1_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="100"/>
    <dynamics damping="0.0" friction="0.0"/>  <!-- not read: 0 or shoulder_psi's value (see there) -->
  </joint>
  <link name="shoulder_theta1_link"/>

  <joint name="shoulder_psi" type="revolute">
    <parent link="shoulder_theta1_link"/>
    <child link="humerus_t"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="100"/>
    <!-- [E] bursa friction of the whole ball shoulder [N m s/rad], isotropic (-d omega on the
         upper arm): the only shoulder damping read (physics/dynamics.py joint_damping); a
         value on shoulder_phi or shoulder_theta1 is refused. Friction is not modelled: 0. -->
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <!-- The seed's t frame: z_t along the humerus. Massless; the bone is `upper_arm`. -->
  <link name="humerus_t"/>

  <!-- (A4) Lambda_tu: x_u = z_t, y_u = -y_t, z_u = x_t. -->
  <joint name="seed_A4" type="fixed">
    <parent link="humerus_t"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="3.141592653589793 -1.5707963267948966 0"/>
  </joint>

  <link name="upper_arm">
    <inertial>
      <!-- COM at 0.436 of the shoulder-elbow length [S Winter fraction], 0.436 * 0.2904 -->
      <origin xyz="0.1266 0 0" rpy="0 0 0"/>
      <mass value="0.18"/>  <!-- [E] plastic humerus, 0.1-0.25 kg (anthropometry.md) -->
      <!-- ixx long axis: solid 15 mm radius cylinder, 0.5 m r^2 [E];
           iyy = izz transverse: m (0.322 l1)^2 [S Winter radius of gyration, E mass] -->
      <inertia ixx="2.03e-5" ixy="0" ixz="0" iyy="1.574e-3" iyz="0" izz="1.574e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.1452 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.014" length="0.2704"/></geometry>
      <material name="bone"><color rgba="0.93 0.90 0.82 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.024"/></geometry>  <!-- humeral head -->
      <material name="bone"><color rgba="0.93 0.90 0.82 1"/></material>
    </visual>
  </link>

  <!-- Elbow: l1 = 0.2904 m along x_u [S arm26 elbow centre below the shoulder centre];
       theta2 about z_u (A6), flexion positive; 0 = straight arm, the stop against
       hyperextension; 2.53 rad = 145 deg full flexion [E plastic skeleton]. -->
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.2904 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="2.53" effort="100" velocity="100"/>
    <dynamics damping="0.0" friction="0.0"/>  <!-- [E] elbow bursa friction [N m s/rad], calibrate -->
  </joint>

  <!-- Radius and ulna fixed together, plus the hand: one rigid body. -->
  <link name="forearm">
    <inertial>
      <!-- COM at 0.682 of the forearm length 0.254 m [S Winter forearm+hand fraction;
           E length, radius of a 1.75 m skeleton] -->
      <origin xyz="0.1732 0 0" rpy="0 0 0"/>
      <mass value="0.20"/>  <!-- [E] plastic radius + ulna + hand bones -->
      <!-- ixx long axis 0.5 m (0.02 m)^2 [E]; transverse m (0.468 * 0.254)^2 [S Winter
           radius of gyration, E mass and length] -->
      <inertia ixx="4.0e-5" ixy="0" ixz="0" iyy="2.826e-3" iyz="0" izz="2.826e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.127 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.012" length="0.254"/></geometry>
      <material name="bone"><color rgba="0.93 0.90 0.82 1"/></material>
    </visual>
    <visual>
      <origin xyz="0.35 0 0" rpy="0 0 0"/>
      <geometry><box size="0.18 0.03 0.08"/></geometry>  <!-- hand, palm facing the body -->
      <material name="bone"><color rgba="0.93 0.90 0.82 1"/></material>
    </visual>
  </link>

  <!-- The hand point the camera tracks: the tip of the middle finger, 0.254 m forearm
       + 0.189 m hand (0.108 x 1.75 m height, Winter [S fraction, E height]). -->
  <joint name="hand_point" type="fixed">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0.443 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hand"/>

  <!-- For MuJoCo's own URDF importer only (Pinocchio and yourdfpy ignore this element): MuJoCo
       refuses moving massless bodies, so it gives the three massless gimbal links of the
       shoulder 1e-9 kg and 1e-15 kg m^2 (a 1e-8 relative change of the arm's 0.38 kg and
       ~1.6e-3 kg m^2). The servos are not in the URDF (muscles.toml); `pantomime export-mjcf`
       writes the complete arm. -->
  <mujoco>
    <compiler boundmass="1e-9" boundinertia="1e-15" discardvisual="true" fusestatic="false"/>
  </mujoco>

</robot>
