<!-- Quadrotor of §5.2.4 (eqs 5.20-5.23, Tables 5.3-5.4): one free rigid body with four thrust
     actuators. Body frame: x forward, y left, z up (along the thrust); the COM is the body
     origin and the principal axes are the body axes. Rotor i sits at body (x, y) =
     (+l,-l), (+l,+l), (-l,+l), (-l,-l) for i = 1..4 (eq. 5.21), l = 0.2 m, and pushes with
     F_i = ctrl_i (N) along body z and twists with C F_i about body z, signs +,-,+,- (the u4
     row of 5.21). Linear drag K1..K6 (Table 5.3) acts on the free joint's six dofs through
     six passive, zero-gain actuators (bias force -k v on one dof each; README.md "Drag").
     Sources of every number: README.md. -->
<mujoco model="quadrotor">
  <compiler angle="radian" autolimits="true"/>
  <!-- g = 9.8 m/s^2 (Table 5.3). RK4 at 1 ms: implicitfast damps a tumbling free body. -->
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.8"/>

  <default>
    <default class="quadrotor">
      <geom contype="0" conaffinity="0" mass="0" rgba="0.25 0.25 0.3 1"/>
      <site type="cylinder" size="0.09 0.004" rgba="0.3 0.6 0.9 0.5" group="1"/>
      <default class="rotor">
        <!-- ctrl = F_i in N (gear z = 1). The reduced model allows negative thrust (Fig. 5.8
             shows F_i < 0; the published run reaches -21.6 N and +36.8 N): the range is wide
             and symmetric on purpose. -->
        <general ctrlrange="-100 100"/>
      </default>
      <default class="drag">
        <!-- Passive: force = gain * ctrl + bias = 0 * ctrl - k * (gear . qvel). Group 3 keeps
             them off the viewer's default actuator list; their ctrl is never used. -->
        <general gainprm="0" biastype="affine" group="3"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="quadrotor" pos="0 0 0" childclass="quadrotor">
      <freejoint name="root"/>
      <!-- m = 2 kg; I = diag(I2, I1, I3) about body (x, y, z) = (roll, pitch, yaw axes):
           I2 = I1 = 1.25 kg m^2, I3 = 2.5 kg m^2 (Table 5.3). A + B = C: a flat body. -->
      <inertial pos="0 0 0" mass="2" diaginertia="1.25 1.25 2.5"/>
      <geom name="hub" type="box" size="0.06 0.06 0.025"/>
      <geom name="arm13" type="capsule" fromto="0.2 -0.2 0 -0.2 0.2 0" size="0.012"/>
      <geom name="arm24" type="capsule" fromto="0.2 0.2 0 -0.2 -0.2 0" size="0.012"/>
      <geom name="nose" type="sphere" pos="0.08 0 0" size="0.02" rgba="0.9 0.3 0.2 1"/>
      <!-- Rotor sites: thrust along the site z axis (= body z). -->
      <site name="rotor1" pos="0.2 -0.2 0" rgba="0.9 0.3 0.2 0.5"/>
      <site name="rotor2" pos="0.2 0.2 0" rgba="0.3 0.6 0.9 0.5"/>
      <site name="rotor3" pos="-0.2 0.2 0" rgba="0.9 0.3 0.2 0.5"/>
      <site name="rotor4" pos="-0.2 -0.2 0" rgba="0.3 0.6 0.9 0.5"/>
      <site name="imu" type="box" size="0.01 0.01 0.01" group="2"/>
    </body>
  </worldbody>

  <actuator>
    <!-- Thrust F_i along site z and yaw moment +-C F_i about site z, C = 1 m (the project's
         choice; Table 5.3 omits C): the u4 row of 5.21 is C (F1 - F2 + F3 - F4) / I3. -->
    <general name="rotor1" class="rotor" site="rotor1" gear="0 0 1 0 0 1"/>
    <general name="rotor2" class="rotor" site="rotor2" gear="0 0 1 0 0 -1"/>
    <general name="rotor3" class="rotor" site="rotor3" gear="0 0 1 0 0 1"/>
    <general name="rotor4" class="rotor" site="rotor4" gear="0 0 1 0 0 -1"/>
    <!-- Linear drag of Table 5.3 on the free joint's dofs: translation along WORLD x, y, z
         (gear axes in the world frame) with K1 = K2 = K3 = 0.010 N s/m; rotation about BODY
         x, y, z (gear axes in the child frame) with l K5, l K4 (l = 0.2 m, K4 = K5 = 0.012
         N s/rad: 0.0024 N m s/rad, the reduced model's moment l K theta') and K6 = 0.012
         N m s/rad. The reduced model puts the rotational ones on Euler rates, this model on
         the body rates p, q, r. -->
    <general name="drag_x" class="drag" joint="root" gear="1 0 0 0 0 0" biasprm="0 0 -0.010"/>
    <general name="drag_y" class="drag" joint="root" gear="0 1 0 0 0 0" biasprm="0 0 -0.010"/>
    <general name="drag_z" class="drag" joint="root" gear="0 0 1 0 0 0" biasprm="0 0 -0.010"/>
    <general name="drag_roll" class="drag" joint="root" gear="0 0 0 1 0 0" biasprm="0 0 -0.0024"/>
    <general name="drag_pitch" class="drag" joint="root" gear="0 0 0 0 1 0" biasprm="0 0 -0.0024"/>
    <general name="drag_yaw" class="drag" joint="root" gear="0 0 0 0 0 1" biasprm="0 0 -0.012"/>
  </actuator>

  <sensor>
    <framepos name="position" objtype="body" objname="quadrotor"/>
    <framequat name="attitude" objtype="body" objname="quadrotor"/>
    <framelinvel name="velocity" objtype="body" objname="quadrotor"/>
    <gyro name="body_rate" site="imu"/>
  </sensor>

  <keyframe>
    <!-- Hover at the origin: F_i = m g / 4 = 4.9 N. -->
    <key name="hover" qpos="0 0 0 1 0 0 0" qvel="0 0 0 0 0 0" ctrl="4.9 4.9 4.9 4.9 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
