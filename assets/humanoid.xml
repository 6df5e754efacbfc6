<!--
  coohoi humanoid: the AMP-humanoid layout (SPEC §2), authored for this project.

  15 bodies in SPEC order, 28 hinges (a 3-hinge joint is an intrinsic XYZ Euler triple), body
  offsets equal to the common AMP-humanoid skeleton so poselib clips replay unchanged.
  Actuators are PD position servos (kp/kv per SPEC §2); the environment maps actions in
  [-1, 1] to joint targets, so ctrl here is a joint angle in radians.
  Hands are spheres that lift by squeezing; their contact settings (condim 4, torsional
  friction, priority) are what made scripted grasps hold (docs/physics.md).
  Angles are in degrees in this file (compiler angle="degree").
-->
<mujoco model="coohoi_humanoid">
  <compiler angle="degree" inertiafromgeom="true"/>

  <default>
    <default class="humanoid">
      <joint type="hinge" limited="true" armature="0.02" damping="5" solimplimit="0 0.99 0.01"/>
      <geom type="capsule" condim="3" friction="1 0.05 0.05" group="1" rgba="0.85 0.62 0.45 1"/>
      <position ctrllimited="false" forcelimited="true"/>
      <default class="abdomen"><joint armature="0.025"/><position kp="1000" kv="100" forcerange="-200 200"/></default>
      <default class="neck"><joint armature="0.03"/><position kp="100" kv="10" forcerange="-50 50"/></default>
      <default class="shoulder"><joint armature="0.02"/><position kp="400" kv="40" forcerange="-150 150"/></default>
      <default class="elbow"><joint armature="0.015"/><position kp="300" kv="30" forcerange="-150 150"/></default>
      <default class="hip"><joint armature="0.03"/><position kp="500" kv="50" forcerange="-300 300"/></default>
      <default class="knee"><joint armature="0.03"/><position kp="500" kv="50" forcerange="-300 300"/></default>
      <default class="ankle"><joint armature="0.05"/><position kp="400" kv="40" forcerange="-150 150"/></default>
      <default class="hand">
        <!-- elliptic cone + condim 4 + torsional friction 0.03 + mu 5: the measured grasp recipe -->
        <geom type="sphere" size="0.04" condim="4" friction="5 0.03 0.0001" priority="1" rgba="0.9 0.7 0.55 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="pelvis" pos="0 0 0.89" childclass="humanoid">
      <freejoint name="root"/>
      <geom name="pelvis" type="sphere" pos="0 0 0.07" size="0.09" density="2226"/>
      <geom name="upper_waist" type="sphere" pos="0 0 0.205" size="0.07" density="2226"/>
      <body name="torso" pos="0 0 0.236151">
        <joint name="abdomen_x" class="abdomen" axis="1 0 0" range="-60 60"/>
        <joint name="abdomen_y" class="abdomen" axis="0 1 0" range="-60 90"/>
        <joint name="abdomen_z" class="abdomen" axis="0 0 1" range="-50 50"/>
        <geom name="torso" type="sphere" pos="0 0 0.12" size="0.11" density="1794"/>
        <geom name="right_clavicle" fromto="-0.0060125 -0.0457775 0.2287955 -0.016835 -0.128177 0.2376182" size="0.045" density="1100"/>
        <geom name="left_clavicle" fromto="-0.0060125 0.0457775 0.2287955 -0.016835 0.128177 0.2376182" size="0.045" density="1100"/>
        <body name="head" pos="0 0 0.223894">
          <joint name="neck_x" class="neck" axis="1 0 0" range="-50 50"/>
          <joint name="neck_y" class="neck" axis="0 1 0" range="-40 60"/>
          <joint name="neck_z" class="neck" axis="0 0 1" range="-45 45"/>
          <geom name="head" type="sphere" pos="0 0 0.175" size="0.095" density="1081"/>
        </body>
        <body name="right_upper_arm" pos="-0.02405 -0.18311 0.2435">
          <joint name="right_shoulder_x" class="shoulder" axis="1 0 0" range="-180 45"/>
          <joint name="right_shoulder_y" class="shoulder" axis="0 1 0" range="-180 60"/>
          <joint name="right_shoulder_z" class="shoulder" axis="0 0 1" range="-90 90"/>
          <geom name="right_upper_arm" fromto="0 0 -0.05 0 0 -0.23" size="0.045" density="982"/>
          <body name="right_lower_arm" pos="0 0 -0.274788">
            <joint name="right_elbow" class="elbow" axis="0 1 0" range="-160 0"/>
            <geom name="right_lower_arm" fromto="0 0 -0.0525 0 0 -0.1875" size="0.04" density="1056"/>
            <body name="right_hand" pos="0 0 -0.258947">
              <geom name="right_hand" class="hand" density="1865"/>
            </body>
          </body>
        </body>
        <body name="left_upper_arm" pos="-0.02405 0.18311 0.2435">
          <joint name="left_shoulder_x" class="shoulder" axis="1 0 0" range="-45 180"/>
          <joint name="left_shoulder_y" class="shoulder" axis="0 1 0" range="-180 60"/>
          <joint name="left_shoulder_z" class="shoulder" axis="0 0 1" range="-90 90"/>
          <geom name="left_upper_arm" fromto="0 0 -0.05 0 0 -0.23" size="0.045" density="982"/>
          <body name="left_lower_arm" pos="0 0 -0.274788">
            <joint name="left_elbow" class="elbow" axis="0 1 0" range="-160 0"/>
            <geom name="left_lower_arm" fromto="0 0 -0.0525 0 0 -0.1875" size="0.04" density="1056"/>
            <body name="left_hand" pos="0 0 -0.258947">
              <geom name="left_hand" class="hand" density="1865"/>
            </body>
          </body>
        </body>
      </body>
      <body name="right_thigh" pos="0 -0.084887 0">
        <joint name="right_hip_x" class="hip" axis="1 0 0" range="-60 15"/>
        <joint name="right_hip_y" class="hip" axis="0 1 0" range="-140 60"/>
        <joint name="right_hip_z" class="hip" axis="0 0 1" range="-60 35"/>
        <geom name="right_thigh" fromto="0 0 -0.06 0 0 -0.36" size="0.055" density="1269"/>
        <body name="right_shin" pos="0 0 -0.421546">
          <joint name="right_knee" class="knee" axis="0 1 0" range="0 160"/>
          <geom name="right_shin" fromto="0 0 -0.045 0 0 -0.355" size="0.05" density="1014"/>
          <body name="right_foot" pos="0 0 -0.40987">
            <joint name="right_ankle_x" class="ankle" axis="1 0 0" range="-30 30"/>
            <joint name="right_ankle_y" class="ankle" axis="0 1 0" range="-55 55"/>
            <joint name="right_ankle_z" class="ankle" axis="0 0 1" range="-40 40"/>
            <geom name="right_foot" type="box" pos="0.045 0 -0.0225" size="0.0885 0.045 0.0275" density="1141"/>
          </body>
        </body>
      </body>
      <body name="left_thigh" pos="0 0.084887 0">
        <joint name="left_hip_x" class="hip" axis="1 0 0" range="-15 60"/>
        <joint name="left_hip_y" class="hip" axis="0 1 0" range="-140 60"/>
        <joint name="left_hip_z" class="hip" axis="0 0 1" range="-35 60"/>
        <geom name="left_thigh" fromto="0 0 -0.06 0 0 -0.36" size="0.055" density="1269"/>
        <body name="left_shin" pos="0 0 -0.421546">
          <joint name="left_knee" class="knee" axis="0 1 0" range="0 160"/>
          <geom name="left_shin" fromto="0 0 -0.045 0 0 -0.355" size="0.05" density="1014"/>
          <body name="left_foot" pos="0 0 -0.40987">
            <joint name="left_ankle_x" class="ankle" axis="1 0 0" range="-30 30"/>
            <joint name="left_ankle_y" class="ankle" axis="0 1 0" range="-55 55"/>
            <joint name="left_ankle_z" class="ankle" axis="0 0 1" range="-40 40"/>
            <geom name="left_foot" type="box" pos="0.045 0 -0.0225" size="0.0885 0.045 0.0275" density="1141"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="abdomen_x" joint="abdomen_x" class="abdomen"/>
    <position name="abdomen_y" joint="abdomen_y" class="abdomen"/>
    <position name="abdomen_z" joint="abdomen_z" class="abdomen"/>
    <position name="neck_x" joint="neck_x" class="neck"/>
    <position name="neck_y" joint="neck_y" class="neck"/>
    <position name="neck_z" joint="neck_z" class="neck"/>
    <position name="right_shoulder_x" joint="right_shoulder_x" class="shoulder"/>
    <position name="right_shoulder_y" joint="right_shoulder_y" class="shoulder"/>
    <position name="right_shoulder_z" joint="right_shoulder_z" class="shoulder"/>
    <position name="right_elbow" joint="right_elbow" class="elbow"/>
    <position name="left_shoulder_x" joint="left_shoulder_x" class="shoulder"/>
    <position name="left_shoulder_y" joint="left_shoulder_y" class="shoulder"/>
    <position name="left_shoulder_z" joint="left_shoulder_z" class="shoulder"/>
    <position name="left_elbow" joint="left_elbow" class="elbow"/>
    <position name="right_hip_x" joint="right_hip_x" class="hip"/>
    <position name="right_hip_y" joint="right_hip_y" class="hip"/>
    <position name="right_hip_z" joint="right_hip_z" class="hip"/>
    <position name="right_knee" joint="right_knee" class="knee"/>
    <position name="right_ankle_x" joint="right_ankle_x" class="ankle"/>
    <position name="right_ankle_y" joint="right_ankle_y" class="ankle"/>
    <position name="right_ankle_z" joint="right_ankle_z" class="ankle"/>
    <position name="left_hip_x" joint="left_hip_x" class="hip"/>
    <position name="left_hip_y" joint="left_hip_y" class="hip"/>
    <position name="left_hip_z" joint="left_hip_z" class="hip"/>
    <position name="left_knee" joint="left_knee" class="knee"/>
    <position name="left_ankle_x" joint="left_ankle_x" class="ankle"/>
    <position name="left_ankle_y" joint="left_ankle_y" class="ankle"/>
    <position name="left_ankle_z" joint="left_ankle_z" class="ankle"/>
  </actuator>
</mujoco>
