<?xml version="1.0"?>
<!-- icub_right_arm: written by tools/dh-to-urdf from data/icub_right_arm.toml; same kinematics -->
<robot name="icub_right_arm">
  <link name="root_link"/>
  <link name="torso_1"/>
  <link name="torso_2"/>
  <link name="chest"/>
  <link name="r_shoulder_1"/>
  <link name="r_shoulder_2"/>
  <link name="r_shoulder_3"/>
  <link name="r_upper_arm"/>
  <link name="r_elbow_1"/>
  <link name="r_forearm"/>
  <link name="r_wrist_1"/>
  <link name="r_hand"/>
  <joint name="torso_pitch" type="fixed">
    <parent link="root_link"/>
    <child link="torso_1"/>
    <origin xyz="0 0 0" rpy="0 -0 0"/>
  </joint>
  <joint name="torso_roll" type="fixed">
    <parent link="torso_1"/>
    <child link="torso_2"/>
    <origin xyz="0.032000000000000001 0 0" rpy="1.5707963267948966 1.5707963267948966 0"/>
  </joint>
  <joint name="torso_yaw" type="fixed">
    <parent link="torso_2"/>
    <child link="chest"/>
    <origin xyz="0 0 -0.0054999999999999997" rpy="-1.5707963267948963 1.3089969389957472 -3.1415926535897931"/>
  </joint>
  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="chest"/>
    <child link="r_shoulder_1"/>
    <origin xyz="-0.023364699999999999 0 -0.14330000000000001" rpy="1.5707963267948966 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6493361431346414" upper="0.16406094968746698" effort="10" velocity="1"/>
  </joint>
  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder_1"/>
    <child link="r_shoulder_2"/>
    <origin xyz="0 0 -0.10774" rpy="1.5707963267948966 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="2.8064894372068823" effort="10" velocity="1"/>
  </joint>
  <joint name="r_shoulder_yaw" type="revolute">
    <parent link="r_shoulder_2"/>
    <child link="r_shoulder_3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948963 -1.3089969389957472 -3.1415926535897931"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6318091892219474" upper="1.387536755335492" effort="10" velocity="1"/>
  </joint>
  <joint name="r_elbow" type="revolute">
    <parent link="r_shoulder_3"/>
    <child link="r_upper_arm"/>
    <origin xyz="-0.014999999999999999 0 -0.15228" rpy="-1.5707963267948966 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.26703537555513246" upper="1.8465583486100006" effort="10" velocity="1"/>
  </joint>
  <joint name="r_wrist_prosup" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_elbow_1"/>
    <origin xyz="0.014999999999999999 0 0" rpy="1.5707963267948966 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="10" velocity="1"/>
  </joint>
  <joint name="r_wrist_pitch" type="revolute">
    <parent link="r_elbow_1"/>
    <child link="r_forearm"/>
    <origin xyz="0 0 -0.13740000000000002" rpy="1.5707963267948966 -1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="0" effort="10" velocity="1"/>
  </joint>
  <joint name="r_wrist_yaw" type="revolute">
    <parent link="r_forearm"/>
    <child link="r_wrist_1"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 -1.2246467991473532e-16 3.1415926535897931"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.34557519189487729" upper="0.69115038378975457" effort="10" velocity="1"/>
  </joint>
  <joint name="r_hand_frame" type="fixed">
    <parent link="r_wrist_1"/>
    <child link="r_hand"/>
    <origin xyz="0.0625 0 0.016" rpy="0 -0 0"/>
  </joint>
</robot>
