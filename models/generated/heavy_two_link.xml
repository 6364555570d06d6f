<!--
  A heavy planar two-link arm (20 and 10 kg links: with light_four_link.xml the link masses span 200 x).
  Generated for scripts/any_arm.sh (issue 18): a planar arm of uniform slender rods in the
  vertical x-z plane (hinge axes 0 -1 0, as models/three_link.xml), centre of mass at mid-link,
  inertia m l^2/12 across the rod, 1e-6 kg m^2 along it. No damping, armature or contacts.
  Links (name, length m, mass kg): shoulder 0.6 20.0, elbow 0.5 10.0.
-->
<mujoco model="heavy_two_link">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="shoulder" type="hinge" axis="0 -1 0" pos="0 0 0"/>
      <inertial pos="0.3 0 0" mass="20.0" diaginertia="1e-6 0.6 0.6"/>
      <geom type="capsule" fromto="0 0 0 0.6 0 0" size="0.015" mass="0" contype="0" conaffinity="0"/>
      <body name="link2" pos="0.6 0 0">
        <joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0"/>
        <inertial pos="0.25 0 0" mass="10.0" diaginertia="1e-6 0.20833333333333334 0.20833333333333334"/>
        <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.015" mass="0" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="shoulder" gear="1"/>
    <motor name="tau2" joint="elbow" gear="1"/>
  </actuator>
</mujoco>
