<!-- Double integrator (eq. 2.52): a 1 kg block on a frictionless slide joint.
     x1 = slide position (m), x2 = slide velocity (m/s); u = actuator force / mass (N = m/s^2 at 1 kg).
     Parameters and their sources: models/double_integrator/README.md. -->
<mujoco model="double_integrator">
  <compiler angle="radian" autolimits="true"/>
  <!-- RK4 at 1 ms: the exact-twin reference (see README for the timestep study). -->
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>

  <default>
    <default class="double_integrator">
      <joint damping="0" armature="0" frictionloss="0"/>
      <geom contype="0" conaffinity="0" rgba="0.2 0.5 0.8 1"/>
    </default>
  </default>

  <worldbody>
    <body name="rail" pos="0 0 0.1">
      <geom name="rail" class="double_integrator" type="box" size="5 0.02 0.01" pos="0 0 -0.06"
            rgba="0.5 0.5 0.5 1" mass="0"/>
      <body name="block" childclass="double_integrator">
        <!-- x1: position along the rail -->
        <joint name="slide" type="slide" axis="1 0 0"/>
        <!-- m = 1 kg: the reduced model's unit mass (u is a force equal to the acceleration) -->
        <geom name="block" type="box" size="0.1 0.1 0.05" mass="1"/>
        <site name="block_center" size="0.01"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- u (N); ctrlrange wide enough for every published law (peak |u| about 60 N). -->
    <motor name="force" joint="slide" gear="1" ctrlrange="-1000 1000"/>
  </actuator>

  <sensor>
    <jointpos name="x1" joint="slide"/>
    <jointvel name="x2" joint="slide"/>
  </sensor>

  <keyframe>
    <key name="equilibrium" qpos="0" qvel="0" ctrl="0"/>
  </keyframe>
</mujoco>
