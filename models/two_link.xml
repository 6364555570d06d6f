<!--
  The plant of section III of the paper (Fig. 3): a two-link planar arm in the vertical plane.

  * Two rigid, massless links of 0.5 m; point masses m1 = 10 kg and m2 = 8 kg at their distal
    ends. MuJoCo needs a positive inertia for a moving body, so each point mass carries a
    negligible 1e-6 kg m^2 (the analytic model reads it back, so both sides stay identical).
  * The arm moves in the x-z plane; gravity is 9.81 m/s^2 along -z.
  * Joint angles are measured as in Craig: q1 from the horizontal +x axis, q2 relative to link 1,
    both positive counter-clockwise seen from +y looking back, hence the hinge axis (0 -1 0).
    q = (-pi/2, 0) hangs straight down, where the reference trajectory (24) starts.
  * Two torque motors, gear 1, no control limits. No contacts (the links never collide).
  * Integrator: RK4. The comparison with the analytic plant is at trajectory level, and both
    sides then integrate the same ODE with the same classical 4th-order scheme and the torque
    held over the step, so what is left is the dynamics itself. MuJoCo's semi-implicit Euler
    would add an O(dt) scheme difference on top, which hides modelling errors of that size.
  * Timestep 0.001 s, the paper's sampling time (one physics step per control step).
-->
<mujoco model="two_link">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4">
    <flag contact="disable"/>
  </option>

  <worldbody>
    <light pos="0 -2 2" dir="0 1 -1"/>
    <body name="link1" pos="0 0 0">
      <joint name="shoulder" type="hinge" axis="0 -1 0" pos="0 0 0"/>
      <inertial pos="0.5 0 0" mass="10" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="link1" type="capsule" fromto="0 0 0 0.5 0 0" size="0.015" mass="0"
            contype="0" conaffinity="0" rgba="0.3 0.5 0.8 1"/>
      <body name="link2" pos="0.5 0 0">
        <joint name="elbow" type="hinge" axis="0 -1 0" pos="0 0 0"/>
        <inertial pos="0.5 0 0" mass="8" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="link2" type="capsule" fromto="0 0 0 0.5 0 0" size="0.015" mass="0"
              contype="0" conaffinity="0" rgba="0.8 0.5 0.3 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="tau1" joint="shoulder" gear="1"/>
    <motor name="tau2" joint="elbow" gear="1"/>
  </actuator>
</mujoco>
