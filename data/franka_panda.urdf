<?xml version="1.0"?>
<!--
  Franka Emika Panda (FER) arm with the Franka Hand and an eye-in-hand camera, written for seegrasp
  from Franka's published parameters (docs/simulation.md lists the sources):
    * joint origins: the modified DH table of the Franka docs with d folded into xyz; every arm
      joint turns about +z of its child frame;
    * position, velocity and effort limits: Franka's joint-limit table for Panda/FER;
    * masses, centres of mass and inertia tensors (about the COM, link frame): FER inertials
      (links 0-7) and the franka_ros hand and finger values;
    * joint damping 0.003 and friction 0 (franka_ros).
  Collision geometry is deliberately simple: URDF has no capsule, so each capsule is a cylinder
  with a sphere at each end; the hand and fingers are boxes. Sizes are rough envelopes, not
  Franka's meshes; each finger reaches 9 mm past the TCP and its 18 mm pad is centred on it.
  No visual elements: seegrasp renders only the grasped object.

  Frames beyond the arm:
    panda_link8      flange, 0.107 m along link7 z (massless frame)
    panda_hand       the hand, turned -45 deg about the flange z
    panda_hand_tcp   between the finger pads' centres, 0.1034 m along the hand z (massless frame)
    panda_camera     the eye-in-hand camera's optical frame: on the hand axis at the palm
                     (0.0584 m along the hand z, where the fingers are mounted), with the hand's
                     orientation: image x = hand x, image y = hand y, optical axis = hand z.
                     The simulator moves it along the axis per object (World::set_camera_reach,
                     the adjustable mount); keep its rpy zero so that the image axes stay
                     aligned with the tool frame.
-->
<robot name="franka_panda">

  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.0172 0.0004 0.0745" rpy="0 0 0"/>
      <mass value="2.3966"/>
      <inertia ixx="0.0090" ixy="0" ixz="0.0020" iyy="0.0115" iyz="0" izz="0.0085"/>
    </inertial>
    <collision>
      <origin xyz="-0.04 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.22 0.16 0.04"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.01 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.10"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.01 0 0.14" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <link name="panda_link1">
    <inertial>
      <origin xyz="0.00033 -0.02204 -0.04762" rpy="0 0 0"/>
      <mass value="2.7907"/>
      <inertia ixx="0.015648" ixy="5.3e-6" ixz="-3.68e-5" iyy="0.014399" iyz="-0.002485" izz="0.005004"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.095" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.19"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.1750"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <link name="panda_link2">
    <inertial>
      <origin xyz="0.00038 -0.09211 0.01908" rpy="0 0 0"/>
      <mass value="2.5420"/>
      <inertia ixx="0.016624" ixy="3.09e-5" ixz="8.4e-6" iyy="0.004625" iyz="0.003559" izz="0.015451"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.06 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.065" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.12 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <link name="panda_link3">
    <inertial>
      <origin xyz="0.05152 0.01696 -0.02971" rpy="0 0 0"/>
      <mass value="2.2513"/>
      <inertia ixx="0.006317" ixy="0.000973" ixz="0.002925" iyy="0.008663" iyz="0.000935" izz="0.006578"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.0825"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0825 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.1750"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05113 0.05825 0.01698" rpy="0 0 0"/>
      <mass value="2.2037"/>
      <inertia ixx="0.007846" ixy="-0.003396" ixz="0.001587" iyy="0.006495" iyz="-0.001815" izz="0.010031"/>
    </inertial>
    <collision>
      <origin xyz="0 0.05 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.1 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.00005 0.03730 -0.09280" rpy="0 0 0"/>
      <mass value="2.2855"/>
      <inertia ixx="0.022970" ixy="-9.5e-6" ixz="-2.06e-5" iyy="0.020951" iyz="0.003823" izz="0.004306"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.26"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.6100"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <link name="panda_link6">
    <inertial>
      <origin xyz="0.06572 -0.00371 0.00153" rpy="0 0 0"/>
      <mass value="1.353"/>
      <inertia ixx="0.000880" ixy="-0.000215" ixz="-0.000119" iyy="0.002778" iyz="1.27e-5" izz="0.002867"/>
    </inertial>
    <collision>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.088"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.088 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>

  <link name="panda_link7">
    <inertial>
      <origin xyz="0.00089 -0.00044 0.05491" rpy="0 0 0"/>
      <mass value="0.35973"/>
      <inertia ixx="0.000195" ixy="1.7e-6" ixz="1.5e-6" iyy="0.000192" iyz="-1.3e-6" izz="0.000179"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>

  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>

  <link name="panda_link8"/>

  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>

  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.06 0.2 0.06"/></geometry>
    </collision>
  </link>

  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>

  <link name="panda_hand_tcp"/>

  <joint name="panda_camera_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_camera"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
  </joint>

  <link name="panda_camera"/>

  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
    <dynamics damping="0.3"/>
  </joint>

  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-6" ixy="0" ixz="0" iyy="2.375e-6" iyz="0" izz="7.5e-7"/>
    </inertial>
    <!-- The finger: its body, set back 3 mm from the inner face, and the pad at the tip
         (18 mm long, centred on the hand's TCP, 0.1034 m along the hand). -->
    <collision>
      <origin xyz="0 0.0115 0.018" rpy="0 0 0"/>
      <geometry><box size="0.02 0.017 0.036"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.01 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.018"/></geometry>
    </collision>
  </link>

  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
    <dynamics damping="0.3"/>
    <mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>
  </joint>

  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-6" ixy="0" ixz="0" iyy="2.375e-6" iyz="0" izz="7.5e-7"/>
    </inertial>
    <!-- The finger: its body, set back 3 mm from the inner face, and the pad at the tip
         (18 mm long, centred on the hand's TCP, 0.1034 m along the hand). -->
    <collision>
      <origin xyz="0 -0.0115 0.018" rpy="0 0 0"/>
      <geometry><box size="0.02 0.017 0.036"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.01 0.045" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.018"/></geometry>
    </collision>
  </link>

</robot>
