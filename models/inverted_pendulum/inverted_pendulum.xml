<!-- Inverted pendulum (eqs 3.70-3.72, Table 3.1): x1' = x2, x2' = 10 sin x1 - 10 x2 + u + xi.
     A rod on a hinge about the world y axis; hinge angle 0 = upright, positive tips the COM
     towards +x (so gravity's torque is +m g l sin x1). Torque actuator with gear J:
     ctrl = u (rad/s^2) gives torque J u. Sources of every number: README.md. -->
<mujoco model="inverted_pendulum">
  <compiler angle="radian" autolimits="true"/>
  <!-- g = 10 m/s^2 (Table 3.1). RK4 at 1 ms: the exact-twin reference. -->
  <option timestep="0.001" integrator="RK4" gravity="0 0 -10"/>

  <default>
    <default class="inverted_pendulum">
      <!-- beta = 0.1 N m s/rad viscous damping; no armature or dry friction. -->
      <joint type="hinge" axis="0 1 0" damping="0.1" armature="0" frictionloss="0"/>
      <geom contype="0" conaffinity="0"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.3">
      <geom name="base" class="inverted_pendulum" type="cylinder" size="0.03 0.02"
            euler="1.5708 0 0" rgba="0.4 0.4 0.4 1" mass="0"/>
      <body name="pole" childclass="inverted_pendulum">
        <joint name="hinge"/>
        <!-- m = 0.1 kg, COM l = 0.1 m above the pivot; inertia about the pivot J = 0.01 kg m^2,
             i.e. 0.009 kg m^2 about the COM on the hinge axis (J - m l^2). -->
        <inertial pos="0 0 0.1" mass="0.1" diaginertia="0.009 0.009 0.0001"/>
        <geom name="pole" type="capsule" fromto="0 0 0 0 0 0.2" size="0.01" mass="0"
              rgba="0.8 0.3 0.2 1"/>
        <site name="tip" pos="0 0 0.2" size="0.012"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- ctrl = u (rad/s^2), torque = gear * ctrl = J u. -->
    <motor name="torque" joint="hinge" gear="0.01" ctrlrange="-1000 1000"/>
  </actuator>

  <sensor>
    <jointpos name="x1" joint="hinge"/>
    <jointvel name="x2" joint="hinge"/>
  </sensor>

  <keyframe>
    <key name="upright" qpos="0" qvel="0" ctrl="0"/>
  </keyframe>
</mujoco>
