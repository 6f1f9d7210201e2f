<!-- Vehicle lane change (§2.7.2, Table 2.4): the bicycle model of eqs 2.83-2.92 as a planar
     rigid body. The chassis moves in the ground plane on two world slides (x, y) and a yaw
     hinge about its centre of gravity, so the mass matrix is diag(m, m, I_z) and MuJoCo's
     world-frame dynamics are eq. 2.84 written in the frame of eq. 2.83.
     Frame: x along the initial direction of travel, y to its left, yaw counter-clockwise
     (z up); body axes: x forward, y left.
     MuJoCo does not model the tires: the side forces of the tire law (eqs 2.85-2.92), the
     front drive force T_f/R_f and the drag A_rho U|U| are computed by the adapter
     (sim/adapters/lane_change.py) before every physics step and applied as a wrench on the
     chassis, the axle forces acting at the sites front_axle and rear_axle.
     The steering angle delta is the ctrl of the zero-gain actuator "steering": it carries
     the value (clamped to ctrlrange) and applies no force; the tire law reads it.
     Sources of every number: README.md. -->
<mujoco model="lane_change">
  <compiler angle="radian" autolimits="true"/>
  <!-- RK4 at 1 ms (README: with the tire forces held over a step the acceleration is
       constant within it and RK4 integrates that held motion exactly). Gravity is normal
       to the plane of motion (no dof along z): it only sets the tire loads m g b/(a+b). -->
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>

  <default>
    <default class="lane_change">
      <joint damping="0" armature="0" frictionloss="0" limited="false"/>
      <geom contype="0" conaffinity="0" mass="0" group="1"/>
      <site group="3" size="0.06"/>
      <default class="wheel">
        <geom type="cylinder" size="0.33 0.11" euler="1.5707963267948966 0 0"
              rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Body origin = centre of gravity (0.55 m above the ground, for display only). -->
    <body name="chassis" pos="0 0 0.55" childclass="lane_change">
      <!-- x_E, y_E: world position of the centre of gravity; theta_r: yaw. The slides
           come first so their axes stay the world's. -->
      <joint name="slide_x" type="slide" axis="1 0 0"/>
      <joint name="slide_y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <!-- m = 1300.2 kg, I_z = 1969 kg m^2 (Table 2.4). Roll/pitch inertias 500/1800 kg m^2
           are placeholders (no roll or pitch dof: they never enter). -->
      <inertial pos="0 0 0" mass="1300.2" diaginertia="500 1800 1969"/>
      <!-- a = 1.258 m, b = 1.612 m (Table 2.4): the axles, on the body x axis. -->
      <site name="front_axle" pos="1.258 0 0"/>
      <site name="rear_axle" pos="-1.612 0 0"/>
      <site name="cg" pos="0 0 0"/>
      <geom name="body" type="box" size="2.25 0.85 0.3" pos="-0.177 0 0.05"
            rgba="0.75 0.2 0.15 1"/>
      <geom name="cabin" type="box" size="1.1 0.75 0.25" pos="-0.45 0 0.6"
            rgba="0.3 0.35 0.45 1"/>
      <!-- Wheels: display only (radius R_f = R_r = 0.33 m, Table 2.4; no contact). -->
      <geom name="wheel_fl" class="wheel" pos="1.258 0.8 -0.22"/>
      <geom name="wheel_fr" class="wheel" pos="1.258 -0.8 -0.22"/>
      <geom name="wheel_rl" class="wheel" pos="-1.612 0.8 -0.22"/>
      <geom name="wheel_rr" class="wheel" pos="-1.612 -0.8 -0.22"/>
      <camera name="chase" pos="-12 0 4" xyaxes="0 -1 0 0.3 0 1"/>
      <camera name="overhead" mode="trackcom" pos="0 0 30" xyaxes="1 0 0 0 1 0"/>
    </body>
  </worldbody>

  <actuator>
    <!-- delta: front steering angle, rad; > 0 steers clockwise (toward -y), the sign of
         the printed b_v < 0. Zero gain and bias: MuJoCo applies no force through it. The
         range +-30 deg is a road-wheel lock (not in the text; the lane change peaks at
         about 20 deg). -->
    <general name="steering" joint="yaw" gainprm="0" biasprm="0 0 0"
             ctrlrange="-0.5235987755982988 0.5235987755982988"/>
  </actuator>

  <sensor>
    <jointpos name="x_E" joint="slide_x"/>
    <jointpos name="y_E" joint="slide_y"/>
    <jointpos name="theta_r" joint="yaw"/>
    <!-- (U, V, 0): the centre of gravity's velocity in body axes; gyro z = r. -->
    <velocimeter name="body_velocity" site="cg"/>
    <gyro name="body_rate" site="cg"/>
  </sensor>

  <keyframe>
    <!-- The operating point of the linearisation: straight running at U = 30 m/s (a
         relative equilibrium with T_f = R_f A_rho U^2 balancing the drag). -->
    <key name="straight_running" qpos="0 0 0" qvel="30 0 0" ctrl="0"/>
  </keyframe>
</mujoco>
