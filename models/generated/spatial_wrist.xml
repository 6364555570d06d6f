<!--
  A spatial five-joint arm with a two-joint wrist, generated for scripts/any_arm.sh (issue 18):
  waist about the vertical z axis, shoulder, elbow and wrist pitch about y, wrist roll about the
  hand's own x axis. Masses 5, 3, 1.5, 0.5, 0.3 kg; upper arm 0.4 m and forearm 0.3 m as
  slender rods (m l^2/12), the wrist and hand as small blocks. Joint damping 0.05 N m s/rad and
  armature 0.005 kg m^2 on every joint (motor inertia), so M(q) and tau* include both.
  No contacts, RK4, timestep 0.001 s.
-->
<mujoco model="spatial_wrist">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <default>
    <joint damping="0.05" armature="0.005"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0">
      <joint name="waist" type="hinge" axis="0 0 1" pos="0 0 0"/>
      <inertial pos="0 0 0.1" mass="5" diaginertia="0.02 0.02 0.01"/>
      <body name="upper_arm" pos="0 0 0.2">
        <joint name="shoulder" type="hinge" axis="0 1 0" pos="0 0 0"/>
        <inertial pos="0.2 0 0" mass="3" diaginertia="1e-4 0.04 0.04"/>
        <body name="forearm" pos="0.4 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" pos="0 0 0"/>
          <inertial pos="0.15 0 0" mass="1.5" diaginertia="1e-4 0.01125 0.01125"/>
          <body name="wrist" pos="0.3 0 0">
            <joint name="wrist_pitch" type="hinge" axis="0 1 0" pos="0 0 0"/>
            <inertial pos="0.04 0 0" mass="0.5" diaginertia="2e-4 3e-4 3e-4"/>
            <body name="hand" pos="0.08 0 0">
              <joint name="wrist_roll" type="hinge" axis="1 0 0" pos="0 0 0"/>
              <inertial pos="0.03 0 0.01" mass="0.3" diaginertia="1e-4 2e-4 2e-4"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="waist" gear="1"/>
    <motor name="tau2" joint="shoulder" gear="1"/>
    <motor name="tau3" joint="elbow" gear="1"/>
    <motor name="tau4" joint="wrist_pitch" gear="1"/>
    <motor name="tau5" joint="wrist_roll" gear="1"/>
  </actuator>
</mujoco>
