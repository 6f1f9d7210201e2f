<!-- TORA, translational oscillator with a rotational actuator (eq. 5.17, normalised units).
     A platform on a horizontal slide, tied to the wall by a linear spring, carries an
     eccentric rotor on a vertical hinge. Masses chosen so the normalisation is the identity
     (1 time unit = sqrt((M + m) / k) = 1 s): M + m = 1 kg, k = 1 N/m, I + m e^2 = 1 kg m^2,
     m e = 0.1 kg m (epsilon = m e / sqrt((I + m e^2)(M + m)) = 0.1).
     The rotor COM sits at (x + e sin theta, e cos theta): the hinge axis is -z.
     Sources of every number: README.md. -->
<mujoco model="tora">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>

  <default>
    <default class="tora">
      <geom contype="0" conaffinity="0"/>
    </default>
  </default>

  <worldbody>
    <geom name="wall" class="tora" type="box" size="0.02 0.6 0.2" pos="-1.6 0 0.2"
          rgba="0.5 0.5 0.5 1" mass="0"/>
    <body name="platform" pos="0 0 0.1" childclass="tora">
      <!-- xi: platform displacement from the spring's rest position; k = 1 N/m -->
      <joint name="slide" type="slide" axis="1 0 0" stiffness="1" springref="0" damping="0"
             armature="0"/>
      <!-- platform mass M = 0.8 kg -->
      <geom name="platform" type="box" size="0.3 0.3 0.05" mass="0.8" rgba="0.2 0.5 0.8 1"/>
      <body name="rotor" pos="0 0 0.07">
        <!-- theta: rotor angle; axis -z puts the COM at (x + e sin theta, e cos theta) -->
        <joint name="hinge" type="hinge" axis="0 0 -1" damping="0" armature="0"/>
        <!-- m = 0.2 kg at e = 0.5 m: m e = 0.1 kg m; own inertia 0.95 kg m^2 about the COM's
             vertical axis, so I + m e^2 = 0.95 + 0.05 = 1 kg m^2 about the hinge -->
        <inertial pos="0 0.5 0" mass="0.2" diaginertia="0.95 0.95 0.95"/>
        <geom name="arm" type="capsule" fromto="0 0 0 0 0.5 0" size="0.015" mass="0"
              rgba="0.8 0.3 0.2 1"/>
        <geom name="bob" type="sphere" pos="0 0.5 0" size="0.05" mass="0" rgba="0.8 0.3 0.2 1"/>
        <site name="rotor_com" pos="0 0.5 0" size="0.01"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- v: rotor torque (N m = normalised torque). The range is wide enough for every
         published law (the text's M(x) variant commands about 300 N m at t = 0): the exact
         twin must not clamp; actuator limits are a separate fidelity rung. -->
    <motor name="rotor_torque" joint="hinge" gear="1" ctrlrange="-1000 1000"/>
  </actuator>

  <sensor>
    <jointpos name="xi" joint="slide"/>
    <jointvel name="xi_dot" joint="slide"/>
    <jointpos name="theta" joint="hinge"/>
    <jointvel name="theta_dot" joint="hinge"/>
  </sensor>

  <keyframe>
    <key name="equilibrium" qpos="0 0" qvel="0 0" ctrl="0"/>
  </keyframe>
</mujoco>
