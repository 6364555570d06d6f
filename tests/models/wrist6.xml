<!--
  Issue 22's check, arm B (tests/own_arms.rs): a light six-joint arm with a spherical-ish wrist,
  written the way MuJoCo Menagerie writes small servo arms, for MuJoCo 2.2.2, and different from
  every shipped model and from tests/models/pedestal_arm.xml: angles in degrees (ranges, euler),
  compiler autolimits="true" (2.2.2 has the attribute, off by default), an upright upper arm
  and a forearm turned 90 deg by its body's euler, masses 0.1 to 0.8 kg from the geoms' mass,
  geared motors (gear 50 to 100) with small ctrlranges, armature standing for the reflected
  rotor inertia, a named camera, a tool site and <exclude> for the base's pairs.
-->
<mujoco model="wrist6">
  <compiler angle="degree" autolimits="true" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="Euler"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="4096"/>
  </visual>

  <asset>
    <material name="servo" rgba="0.1 0.1 0.1 1"/>
    <material name="bracket" rgba="0.9 0.9 0.92 1"/>
    <material name="floor" rgba="0.4 0.45 0.5 1"/>
  </asset>

  <default>
    <default class="wrist6">
      <geom type="capsule" material="bracket" condim="3" friction="0.8 0.02 0.001"/>
      <joint type="hinge" axis="0 1 0" damping="0.2" armature="0.02"/>
      <motor ctrlrange="-0.1 0.1" gear="100"/>
      <default class="wrist">
        <joint damping="0.05" armature="0.005"/>
        <motor ctrlrange="-0.04 0.04" gear="50"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 1.5" directional="true"/>
    <camera name="side" pos="0.9 -0.9 0.6" xyaxes="0.707 0.707 0 -0.3 0.3 0.9"/>
    <geom name="floor" type="plane" size="1 1 0.05" material="floor"/>
    <body name="base" pos="0 0 0" childclass="wrist6">
      <geom name="base" type="cylinder" size="0.05 0.03" pos="0 0 0.03" mass="1" material="servo"/>
      <body name="turret" pos="0 0 0.06">
        <joint name="waist" axis="0 0 1" range="-160 160"/>
        <geom name="turret" fromto="0 0 0 0 0 0.06" size="0.03" mass="0.8" material="servo"/>
        <body name="upper_arm" pos="0 0 0.07">
          <joint name="shoulder" range="-100 100"/>
          <geom name="upper_arm" fromto="0 0 0 0 0 0.22" size="0.02" mass="0.5"/>
          <body name="forearm" pos="0 0 0.22" euler="0 90 0">
            <joint name="elbow" range="-140 140"/>
            <geom name="forearm" fromto="0 0 0 0 0 0.18" size="0.018" mass="0.35"/>
            <body name="wrist_roll_link" pos="0 0 0.18">
              <joint name="wrist_roll" class="wrist" axis="0 0 1" range="-170 170"/>
              <geom name="wrist_roll_link" fromto="0 0 0 0 0 0.04" size="0.016" mass="0.2" material="servo"/>
              <body name="wrist_pitch_link" pos="0 0 0.05">
                <joint name="wrist_pitch" class="wrist" range="-110 110"/>
                <geom name="wrist_pitch_link" fromto="0 0 0 0 0 0.05" size="0.014" mass="0.15"/>
                <body name="flange" pos="0 0 0.06">
                  <joint name="wrist_yaw" class="wrist" axis="0 0 1" range="-170 170"/>
                  <geom name="flange" type="box" size="0.03 0.01 0.01" pos="0 0 0.01" mass="0.1" material="servo"/>
                  <site name="tcp" pos="0 0 0.03" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="base" body2="turret"/>
    <exclude body1="base" body2="upper_arm"/>
  </contact>

  <actuator>
    <motor name="waist" joint="waist" class="wrist6"/>
    <motor name="shoulder" joint="shoulder" class="wrist6" ctrlrange="-0.12 0.12"/>
    <motor name="elbow" joint="elbow" class="wrist6"/>
    <motor name="wrist_roll" joint="wrist_roll" class="wrist"/>
    <motor name="wrist_pitch" joint="wrist_pitch" class="wrist"/>
    <motor name="wrist_yaw" joint="wrist_yaw" class="wrist"/>
  </actuator>
</mujoco>
