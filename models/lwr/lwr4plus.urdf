<?xml version="1.0"?>
<!--
KUKA LWR 4+ arm for srnn_drake, written from published numbers (no meshes).

Sources (tags as in the project's reference notes, lwr_params.md section 9):
  [CEP]  CentroEPiaggio/kuka-lwr, lwr_description/model/kuka_lwr.urdf.xacro:
         joint origins, axes, position/velocity/effort limits, collision radii.
  [ISIR] kuka-isir/rtt_lwr, lwr_description/urdf/lwr.urdf.xacro: CAD masses,
         centres of mass and inertias ("set C"), moved into [CEP] link frames.
  [DH]   Gaz, Flacco, De Luca (ICRA 2014) standard-DH table via
         petercorke/robotics-toolbox-matlab models/mdl_LWR.m: 0.31/0.40/0.39
         cross-check of the summed link lengths.
  [MEAS] measured on this project's machine (drake 1.51.1), see
         docs/station.md and drake_measurements.md section 1.

Conventions: every link frame is parallel to the base frame at q = 0 (the arm
points straight up); each joint origin is a pure z offset from the previous
joint frame ([CEP]).  Summed lengths: base plate -> shoulder 0.3105, shoulder ->
elbow 0.40, elbow -> wrist centre 0.39, wrist centre -> flange 0.078 ([CEP],
[ISIR], [DH]).  Joint axes z, -y, z, +y, z, -y, z ([CEP]).

Inertials: [ISIR] set C, COM z shifted from [ISIR] to [CEP] joint positions
(COM_z_CEP = COM_z_ISIR + z_origin_ISIR - z_origin_CEP: -0.008 for link 1,
-0.0085 for links 3 and 5, 0 for the others).  Three [ISIR] tensors are
implausible (decimal shifts); they are replaced as lwr_params.md 3.3 proposes:
link 1 = link 3's tensor with iyz mirrored, link 6 = [ISIR] / 10, link 7 =
[ISIR] / 1000.  All tensors are positive definite and satisfy the triangle
inequality (tests/test_models.py checks it).  Inertias are about the COM.

Actuators: one SimpleTransmission per joint with drake:rotor_inertia and
drake:gear_ratio.  Reflected inertia = rotor_inertia * gear_ratio^2
= 0.128 kg m^2 (A1-A4) and 0.020 kg m^2 (A5-A7).  These are engineering
choices, not KUKA data: the order of magnitude sits below the grouped joint
inertias IA3..IA7 = 0.4-2.0 kg m^2 attributed to Jubien et al. 2014 (via
ISIR-SYROCO/kukaKDL), and without them the light wrist makes the model stiff
([MEAS]: 345 s for a 1 s passive fall of the continuous plant; 60x worse a7
tracking in the discrete plant).  Gear ratio 160 is a typical harmonic-drive
ratio for this arm class (assumption).

Collision: capsules of radius 0.07 ([CEP] uses r = 0.07 spheres and
cylinders), a sphere of radius 0.08 at the wrist centre (FloBaRoID's wrist
sphere), and the [CEP] flange cylinder r 0.04 x 0.05.  Link 5's capsule and
link 7's cylinder overlap across the 0.078 m link 6 at rest, so the wrist
links (and the tool the station welds to the flange) are one collision filter
group.  The tool stick is not in this file: its length is a scenario choice,
so srnn_drake.station adds it (a "tool" body welded to link_7 plus a
"tool_tip" frame).

No joint damping or friction: SAP treats joint damping implicitly but the
inverse-dynamics controller does not model it, and that mismatch showed up as
tracking error on the light wrist ([MEAS]).
-->
<robot xmlns:drake="http://drake.mit.edu" name="lwr4plus">

  <material name="kuka_orange"><color rgba="0.96 0.47 0.13 1.0"/></material>
  <material name="kuka_grey"><color rgba="0.55 0.55 0.57 1.0"/></material>

  <!-- ============================== base (link_0) ============================== -->
  <link name="link_0">
    <inertial>
      <!-- [ISIR] link_0: m 1.2103, COM (-0.00064, 0, 0.04823), I diag. -->
      <origin xyz="-0.00064 0 0.04823" rpy="0 0 0"/>
      <mass value="1.2103"/>
      <inertia ixx="0.02626" ixy="0" ixz="0" iyy="0.02807" iyz="0" izz="0.03070"/>
    </inertial>
    <visual>
      <!-- [CEP] base cylinder r 0.07, length 0.11, centred at z 0.055. -->
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.11"/></geometry>
      <material name="kuka_grey"/>
    </visual>
    <collision name="link_0_collision">
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.11"/></geometry>
    </collision>
  </link>

  <!-- ============================== J1 (A1) ============================== -->
  <joint name="joint_1" type="revolute">
    <!-- [CEP] origin z 0.11, axis +z; limit +-170 deg = +-2.9671 rad;
         velocity 110 deg/s = 1.9199 rad/s; effort 176 N m. -->
    <parent link="link_0"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" velocity="1.9199" effort="176"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link_1">
    <inertial>
      <!-- [ISIR] link_1 m 2.3034, COM (0, 0.02333, 0.11815 - 0.008);
           tensor = [ISIR] link_3 with iyz mirrored (lwr_params.md 3.3). -->
      <origin xyz="0 0.02333 0.11015" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.01561" ixy="0" ixz="0" iyy="0.01535" iyz="0.00319" izz="0.00441"/>
    </inertial>
    <visual>
      <!-- capsule from J1 (z 0) to the shoulder (z 0.2005, [CEP]). -->
      <origin xyz="0 0 0.10025" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.2005"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="link_1_collision">
      <!-- r 0.07 ([CEP]). -->
      <origin xyz="0 0 0.10025" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.2005"/></geometry>
    </collision>
  </link>

  <!-- ============================== J2 (A2) ============================== -->
  <joint name="joint_2" type="revolute">
    <!-- [CEP] origin z 0.2005 (shoulder at 0.3105), axis -y; +-120 deg =
         +-2.0944 rad; 110 deg/s = 1.9199 rad/s; 176 N m. -->
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.2005" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0944" upper="2.0944" velocity="1.9199" effort="176"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link_2">
    <inertial>
      <!-- [ISIR] link_2 (same origin as [CEP]). -->
      <origin xyz="0 -0.03275 0.07366" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.01423" ixy="0" ixz="0" iyy="0.01413" iyz="0.00228" izz="0.00425"/>
    </inertial>
    <visual>
      <!-- first half of the upper arm, shoulder (z 0) to J3 (z 0.20). -->
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.20"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="link_2_collision">
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.20"/></geometry>
    </collision>
  </link>

  <!-- ============================== J3 (E1) ============================== -->
  <joint name="joint_3" type="revolute">
    <!-- [CEP] origin z 0.20, axis +z; +-170 deg; 128 deg/s = 2.2340 rad/s;
         100 N m. -->
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" velocity="2.2340" effort="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link_3">
    <inertial>
      <!-- [ISIR] link_3, COM z 0.11815 - 0.0085. -->
      <origin xyz="0 -0.02333 0.10965" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.01561" ixy="0" ixz="0" iyy="0.01535" iyz="-0.00319" izz="0.00441"/>
    </inertial>
    <visual>
      <!-- second half of the upper arm, J3 to the elbow (z 0.20). -->
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.20"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="link_3_collision">
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.20"/></geometry>
    </collision>
  </link>

  <!-- ============================== J4 (A3) ============================== -->
  <joint name="joint_4" type="revolute">
    <!-- [CEP] origin z 0.20 (elbow, shoulder + 0.40), axis +y; +-120 deg;
         128 deg/s = 2.2340 rad/s; 100 N m. -->
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" velocity="2.2340" effort="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link_4">
    <inertial>
      <!-- [ISIR] link_4 (same origin as [CEP]). -->
      <origin xyz="0 0.03274 0.07366" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.01423" ixy="0" ixz="0" iyy="0.01413" iyz="-0.00228" izz="0.00425"/>
    </inertial>
    <visual>
      <!-- first part of the forearm, elbow to J5 (z 0.20). -->
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.20"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="link_4_collision">
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.20"/></geometry>
    </collision>
  </link>

  <!-- ============================== J5 (A4) ============================== -->
  <joint name="joint_5" type="revolute">
    <!-- [CEP] origin z 0.20, axis +z; +-170 deg; 204 deg/s = 3.5605 rad/s;
         100 N m. -->
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" velocity="3.5605" effort="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link_5">
    <inertial>
      <!-- [ISIR] link_5 m 1.6006, COM z 0.08621 - 0.0085. -->
      <origin xyz="0 0.02078 0.07771" rpy="0 0 0"/>
      <mass value="1.6006"/>
      <inertia ixx="0.00881" ixy="0" ixz="0" iyy="0.00814" iyz="0.00261" izz="0.00360"/>
    </inertial>
    <visual>
      <!-- rest of the forearm, J5 to the wrist centre (z 0.19, [CEP]). -->
      <origin xyz="0 0 0.095" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.19"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="link_5_collision">
      <origin xyz="0 0 0.095" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.19"/></geometry>
    </collision>
  </link>

  <!-- ============================== J6 (A5) ============================== -->
  <joint name="joint_6" type="revolute">
    <!-- [CEP] origin z 0.19 (wrist centre), axis -y; +-120 deg;
         184 deg/s = 3.2114 rad/s; 38 N m. -->
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.19" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0944" upper="2.0944" velocity="3.2114" effort="38"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link_6">
    <inertial>
      <!-- [ISIR] link_6 m 1.4930, COM (0, -0.00452, -0.00295); tensor =
           [ISIR] / 10 (a solid sphere 1.49 kg, r 0.07 gives 0.0029). -->
      <origin xyz="0 -0.00452 -0.00295" rpy="0 0 0"/>
      <mass value="1.4930"/>
      <inertia ixx="0.002985" ixy="0" ixz="0" iyy="0.002998" iyz="0" izz="0.003236"/>
    </inertial>
    <visual>
      <!-- wrist sphere r 0.08 (FloBaRoID wrist sphere). -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="link_6_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>

  <!-- ============================== J7 (A6) ============================== -->
  <joint name="joint_7" type="revolute">
    <!-- [CEP] origin z 0.078 (flange face = link_7 origin), axis +z;
         +-170 deg; 184 deg/s = 3.2114 rad/s; 38 N m. -->
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" velocity="3.2114" effort="38"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="link_7">
    <inertial>
      <!-- [ISIR] link_7 m 0.1087, COM (0, 0, -0.01581); tensor = [ISIR] /
           1000 (a disc 0.11 kg, r 0.036 gives 7e-5). -->
      <origin xyz="0 0 -0.01581" rpy="0 0 0"/>
      <mass value="0.1087"/>
      <inertia ixx="4.179e-5" ixy="0" ixz="0" iyy="4.179e-5" iyz="0" izz="7.008e-5"/>
    </inertial>
    <visual>
      <!-- [CEP] flange cylinder r 0.04, length 0.05, ending at the flange face. -->
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.05"/></geometry>
      <material name="kuka_grey"/>
    </visual>
    <collision name="link_7_collision">
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.05"/></geometry>
    </collision>
  </link>

  <!-- The wrist capsules overlap at rest (link_5 vs link_7 across link_6):
       ignore collisions inside the wrist group. -->
  <drake:collision_filter_group name="wrist">
    <drake:member link="link_5"/>
    <drake:member link="link_6"/>
    <drake:member link="link_7"/>
    <drake:ignored_collision_filter_group name="wrist"/>
  </drake:collision_filter_group>

  <!-- ============================== actuators ============================== -->
  <!-- rotor_inertia * gear_ratio^2: 5e-6 * 160^2 = 0.128 kg m^2 (A1-A4),
       7.8e-7 * 160^2 = 0.020 kg m^2 (A5-A7); engineering choice, see header. -->
  <transmission name="joint_1_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="A1">
      <drake:rotor_inertia value="5e-6"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="joint_2_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="A2">
      <drake:rotor_inertia value="5e-6"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="joint_3_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_3"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="E1">
      <drake:rotor_inertia value="5e-6"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="joint_4_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_4"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="A3">
      <drake:rotor_inertia value="5e-6"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="joint_5_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_5"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="A4">
      <drake:rotor_inertia value="7.8e-7"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="joint_6_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_6"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="A5">
      <drake:rotor_inertia value="7.8e-7"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="joint_7_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_7"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="A6">
      <drake:rotor_inertia value="7.8e-7"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
</robot>
