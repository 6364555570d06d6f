<!--
  A light planar four-link arm (0.1 to 0.4 kg links).
  Generated for scripts/any_arm.sh (issue 18): a planar arm of uniform slender rods in the
  vertical x-z plane (hinge axes 0 -1 0, as models/three_link.xml), centre of mass at mid-link,
  inertia m l^2/12 across the rod, 1e-6 kg m^2 along it. No damping, armature or contacts.
  Links (name, length m, mass kg): j1 0.3 0.4, j2 0.25 0.3, j3 0.2 0.2, j4 0.15 0.1.
-->
<mujoco model="light_four_link">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="j1" type="hinge" axis="0 -1 0" pos="0 0 0"/>
      <inertial pos="0.15 0 0" mass="0.4" diaginertia="1e-6 0.0029999999999999996 0.0029999999999999996"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.015" mass="0" contype="0" conaffinity="0"/>
      <body name="link2" pos="0.3 0 0">
        <joint name="j2" type="hinge" axis="0 -1 0" pos="0 0 0"/>
        <inertial pos="0.125 0 0" mass="0.3" diaginertia="1e-6 0.0015624999999999999 0.0015624999999999999"/>
        <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.015" mass="0" contype="0" conaffinity="0"/>
        <body name="link3" pos="0.25 0 0">
          <joint name="j3" type="hinge" axis="0 -1 0" pos="0 0 0"/>
          <inertial pos="0.1 0 0" mass="0.2" diaginertia="1e-6 0.0006666666666666669 0.0006666666666666669"/>
          <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.015" mass="0" contype="0" conaffinity="0"/>
          <body name="link4" pos="0.2 0 0">
            <joint name="j4" type="hinge" axis="0 -1 0" pos="0 0 0"/>
            <inertial pos="0.075 0 0" mass="0.1" diaginertia="1e-6 0.00018749999999999998 0.00018749999999999998"/>
            <geom type="capsule" fromto="0 0 0 0.15 0 0" size="0.015" mass="0" contype="0" conaffinity="0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="j1" gear="1"/>
    <motor name="tau2" joint="j2" gear="1"/>
    <motor name="tau3" joint="j3" gear="1"/>
    <motor name="tau4" joint="j4" gear="1"/>
  </actuator>
</mujoco>
