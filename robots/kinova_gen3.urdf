<?xml version="1.0"?>
<!--
  kinova: a 7-DOF arm with the Kinova Gen3's kinematics, written from the D-H parameters and
  joint limits of Kinova's Gen3 user guide, in the modified convention (joints 1, 3, 5, 7 turn without limit on
  the real arm and are bounded at +-180 deg here; velocity limits are not Kinova's: 1 rad/s). Links
  are capsules of radius 0.05 m between consecutive joint origins, plus the base column; a coarse
  stand-in for the actuator shells (example-robot-data ships no Gen3 meshes). The tip frame "flange"
  is the tool flange, 1.1873 m above the base at the zero configuration.
  Regenerate with armswarm.urdf.modified_dh_urdf(GEN3_DH, GEN3_LIMITS, flange=GEN3_FLANGE,
  link_radius=0.05, base_capsule=True, name="kinova_gen3").
-->
<robot name="kinova_gen3">
  <link name="base_link">
    <collision name="base_link_capsule">
      <origin xyz="0.0 2.0500587417726694e-17 0.1674" rpy="0.0 1.2246467991473532e-16 1.5707963267948966"/>
      <geometry><cylinder radius="0.05" length="0.2348"/></geometry>
    </collision>
    <collision_checking><capsule name="base_link_capsule"/></collision_checking>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 3.487794083971662e-17 0.2848" rpy="3.141592653589793 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1.0"/>
  </joint>
  <link name="link1">
    <collision name="link1_capsule">
      <origin xyz="0.0 0.005900000000000001 -3.6127080574846923e-19" rpy="0.0 1.5707963267948968 1.5707963267948966"/>
      <geometry><cylinder radius="0.05" length="0.011800000000000001"/></geometry>
    </collision>
    <collision_checking><capsule name="link1_capsule"/></collision_checking>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.0 0.011800000000000001 -7.225416114969385e-19" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2497294058206907" upper="2.2497294058206907" effort="10" velocity="1.0"/>
  </joint>
  <link name="link2">
    <collision name="link2_capsule">
      <origin xyz="0.0 -0.2104 -1.2883284327030155e-17" rpy="0.0 1.5707963267948968 -1.5707963267948966"/>
      <geometry><cylinder radius="0.05" length="0.4208"/></geometry>
    </collision>
    <collision_checking><capsule name="link2_capsule"/></collision_checking>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.0 -0.4208 -2.576656865406031e-17" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1.0"/>
  </joint>
  <link name="link3">
    <collision name="link3_capsule">
      <origin xyz="0.0 0.0064 -3.9188697572715304e-19" rpy="0.0 1.5707963267948968 1.5707963267948966"/>
      <geometry><cylinder radius="0.05" length="0.0128"/></geometry>
    </collision>
    <collision_checking><capsule name="link3_capsule"/></collision_checking>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0 0.0128 -7.837739514543061e-19" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5795966344476193" upper="2.5795966344476193" effort="10" velocity="1.0"/>
  </joint>
  <link name="link4">
    <collision name="link4_capsule">
      <origin xyz="0.0 -0.15715 -9.622662224300328e-18" rpy="0.0 1.5707963267948968 -1.5707963267948966"/>
      <geometry><cylinder radius="0.05" length="0.3143"/></geometry>
    </collision>
    <collision_checking><capsule name="link4_capsule"/></collision_checking>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.0 -0.3143 -1.9245324448600657e-17" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1.0"/>
  </joint>
  <link name="link5">
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.0 -0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0996310901491784" upper="2.0996310901491784" effort="10" velocity="1.0"/>
  </joint>
  <link name="link6">
    <collision name="link6_capsule">
      <origin xyz="0.0 -0.0837 -5.125146854431673e-18" rpy="0.0 1.5707963267948968 -1.5707963267948966"/>
      <geometry><cylinder radius="0.05" length="0.1674"/></geometry>
    </collision>
    <collision_checking><capsule name="link6_capsule"/></collision_checking>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0.0 -0.1674 -1.0250293708863346e-17" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1.0"/>
  </joint>
  <link name="link7">
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link7"/>
    <child link="flange"/>
    <origin xyz="0.0 -0.0 -0.0" rpy="3.141592653589793 0.0 0.0"/>
  </joint>
  <link name="flange"/>
</robot>
