<!--
  A four-joint arm written the way a user (or MuJoCo Menagerie) writes one, not the way the
  paper's arms are: defaults classes, masses from the geoms (density), a floor, joint ranges,
  motors with control ranges, MuJoCo's default timestep (0.002 s, Euler) and default contact
  settings (contype = conaffinity = 1 on every geom). It is the test of issue 22 item 4:
  smfel must accept it as MuJoCo 2.2.2 accepts it.

  * Base on the floor (fixed), a yaw joint about z, then three pitch joints (shoulder, elbow,
    wrist) about y: a spatial chain.
  * Links are capsules of aluminium-like density 2700 kg/m^3 (MuJoCo computes masses and
    inertias from the geoms: inertiafromgeom="auto", the default).
  * Joint ranges with limited="true" (MuJoCo 2.2.2 has no compiler autolimits), a little
    damping and armature as real joints have, and motors with ctrlrange.
  * Neighbouring links touch at the joints: MuJoCo filters these parent-child pairs
    (filterparent, on by default), but not a pair with a body welded to the world, so the
    base's pairs with the turntable and the upper arm are excluded explicitly.
-->
<mujoco model="user_arm">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81"/>

  <default>
    <default class="arm">
      <joint type="hinge" limited="true" damping="0.1" armature="0.01"/>
      <geom type="capsule" density="2700" rgba="0.7 0.7 0.75 1"/>
      <motor ctrllimited="true" gear="1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 -1.5 2" dir="0 1 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.3 0.35 0.4 1"/>
    <body name="base" pos="0 0 0" childclass="arm">
      <geom name="base" type="cylinder" size="0.06 0.05" pos="0 0 0.05"/>
      <body name="turntable" pos="0 0 0.1">
        <joint name="yaw" axis="0 0 1" range="-2.5 2.5"/>
        <geom name="turntable" fromto="0 0 0 0 0 0.1" size="0.04"/>
        <body name="upper_arm" pos="0 0 0.1">
          <joint name="shoulder" axis="0 1 0" range="-2 2"/>
          <geom name="upper_arm" fromto="0 0 0 0.3 0 0" size="0.03"/>
          <body name="forearm" pos="0.3 0 0">
            <joint name="elbow" axis="0 1 0" range="-2.5 2.5"/>
            <geom name="forearm" fromto="0 0 0 0.25 0 0" size="0.025"/>
            <body name="hand" pos="0.25 0 0">
              <joint name="wrist" axis="0 1 0" range="-2 2"/>
              <geom name="hand" fromto="0 0 0 0.1 0 0" size="0.02"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="base" body2="turntable"/>
    <exclude body1="base" body2="upper_arm"/>
  </contact>

  <actuator>
    <motor name="yaw" joint="yaw" class="arm" ctrlrange="-20 20"/>
    <motor name="shoulder" joint="shoulder" class="arm" ctrlrange="-40 40"/>
    <motor name="elbow" joint="elbow" class="arm" ctrlrange="-20 20"/>
    <motor name="wrist" joint="wrist" class="arm" ctrlrange="-5 5"/>
  </actuator>
</mujoco>
