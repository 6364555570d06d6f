<!--
  Issue 22's check, arm A (tests/own_arms.rs): a three-joint arm on a pedestal, written the way
  a user copying MuJoCo Menagerie's idioms writes one for MuJoCo 2.2.2, and different from every
  shipped model: a base yaw about z, then a shoulder and an elbow pitching about y; masses of a
  few kg given by <inertial> (menagerie style), visual and collision geoms in their own default
  classes, a checkered floor, a keyframe, sensors, a tool site, joint friction loss, and gear 1
  motors with ctrlrange. About 0.6 m of reach.
-->
<mujoco model="pedestal_arm">
  <compiler angle="radian" meshdir="assets"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>

  <statistic center="0.2 0 0.5" extent="1"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
    <material name="metal" rgba="0.75 0.75 0.8 1"/>
    <material name="dark" rgba="0.2 0.2 0.22 1"/>
  </asset>

  <default>
    <default class="pedestal_arm">
      <joint limited="true" armature="0.05" damping="0.5" frictionloss="0.1"/>
      <motor ctrllimited="true"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" material="metal"/>
      </default>
      <default class="collision">
        <geom type="capsule" group="3"/>
      </default>
      <site size="0.01" rgba="1 0 0 1" group="4"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 0 2" mode="trackcom"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>
    <body name="pedestal" childclass="pedestal_arm">
      <geom name="pedestal" class="collision" type="cylinder" size="0.08 0.15" pos="0 0 0.15"/>
      <geom class="visual" type="cylinder" size="0.08 0.15" pos="0 0 0.15" material="dark"/>
      <body name="column" pos="0 0 0.3">
        <inertial pos="0 0 0.08" mass="3.5" diaginertia="0.012 0.012 0.008"/>
        <joint name="base_yaw" axis="0 0 1" range="-3.1 3.1"/>
        <geom name="column" class="collision" size="0.05" fromto="0 0 0 0 0 0.16"/>
        <geom class="visual" size="0.05" fromto="0 0 0 0 0 0.16"/>
        <body name="upper_link" pos="0 0 0.2">
          <inertial pos="0.16 0 0" mass="2.2" diaginertia="0.002 0.022 0.022"/>
          <joint name="shoulder_pitch" axis="0 1 0" range="-1.9 1.9"/>
          <geom name="upper_link" class="collision" size="0.04" fromto="0 0 0 0.33 0 0"/>
          <geom class="visual" size="0.04" fromto="0 0 0 0.33 0 0"/>
          <body name="lower_link" pos="0.33 0 0">
            <inertial pos="0.13 0 0" mass="1.1" diaginertia="0.0008 0.008 0.008"/>
            <joint name="elbow_pitch" axis="0 1 0" range="-2.6 2.6"/>
            <geom name="lower_link" class="collision" size="0.03" fromto="0 0 0 0.27 0 0"/>
            <geom class="visual" size="0.03" fromto="0 0 0 0.27 0 0"/>
            <site name="tool" pos="0.29 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="pedestal" body2="column"/>
    <exclude body1="pedestal" body2="upper_link"/>
  </contact>

  <actuator>
    <motor name="base_yaw" joint="base_yaw" class="pedestal_arm" ctrlrange="-40 40"/>
    <motor name="shoulder_pitch" joint="shoulder_pitch" class="pedestal_arm" ctrlrange="-80 80"/>
    <motor name="elbow_pitch" joint="elbow_pitch" class="pedestal_arm" ctrlrange="-40 40"/>
  </actuator>

  <sensor>
    <jointpos name="base_yaw_pos" joint="base_yaw"/>
    <jointpos name="shoulder_pitch_pos" joint="shoulder_pitch"/>
    <jointpos name="elbow_pitch_pos" joint="elbow_pitch"/>
    <framepos name="tool_pos" objtype="site" objname="tool"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 -0.6 1.0" ctrl="0 0 0"/>
  </keyframe>
</mujoco>
