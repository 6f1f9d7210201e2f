<!-- Car of §5.3 (eq. 5.36, Fig. 5.10): four wheels on a ground plane, driven rear wheels
     through an open differential, front wheels steered by an Ackermann linkage.
     Frames: the chassis frame's origin is the midpoint of the rear axle at wheel-centre
     height, +x forward, +y to the left, +z up. Its heading in the ground plane is theta,
     the angle of the virtual (bicycle) steering joint "steer" is phi of eq. 5.36; the two
     knuckles follow it through the Ackermann polynomials below.
     The ground plane is part of the physics (the only contacts of the project), so it is
     in this file; scene.xml adds light, cameras and the sky. Sources of every number:
     README.md. -->
<mujoco model="car">
  <compiler angle="radian" autolimits="true"/>
  <!-- implicitfast at 0.5 ms (two steps per 1 ms control period): the servos' velocity
       terms (drive and steering kv) are integrated implicitly; the tyre contacts have the
       smallest time constant MuJoCo allows at this step (solref 1 ms = 2 h), which sets the
       tyres' creep v_slip = a_c * 1 ms / 2; elliptic cones with impratio 10 stiffen the
       friction rows against the normal one. See README.md. -->
  <option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.81" cone="elliptic"
          impratio="10"/>

  <default>
    <default class="car">
      <joint damping="0" armature="0" frictionloss="0"/>
      <geom contype="0" conaffinity="0" density="0" group="2"/>
      <default class="wheel">
        <!-- r = 0.15 m: the sphere's contact point lies under the wheel centre on the
             steering axis (no scrub radius, no torsional friction with condim 3). -->
        <geom type="sphere" size="0.15" contype="1" conaffinity="0" condim="3" friction="1.5"
              solref="0.001 1" solimp="0.95 0.99 0.001" group="3" rgba="0.1 0.1 0.1 0"/>
        <default class="tyre">
          <geom type="cylinder" size="0.15 0.05" euler="1.5707963267948966 0 0" contype="0"
                conaffinity="0" group="1" rgba="0.12 0.12 0.12 1"/>
        </default>
        <default class="hub">
          <geom type="cylinder" size="0.08 0.052" euler="1.5707963267948966 0 0" contype="0"
                conaffinity="0" group="1" rgba="0.75 0.75 0.78 1"/>
        </default>
        <joint type="hinge" axis="0 1 0"/>
      </default>
      <default class="knuckle">
        <joint type="hinge" axis="0 0 1" range="-1.25 1.25"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="ground" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             width="512" height="512"/>
    <material name="ground" texture="ground" texrepeat="10 10" reflectance="0"/>
  </asset>

  <worldbody>
    <!-- Tyre-ground friction mu = 1.5 (the larger of the two geoms' values is used). -->
    <geom name="ground" type="plane" size="10 10 0.1" material="ground" friction="1.5"
          contype="1" conaffinity="1" condim="3" solref="0.001 1" solimp="0.95 0.99 0.001"/>
    <body name="chassis" pos="0 0 0.15" childclass="car">
      <freejoint name="root"/>
      <!-- 16 kg, COM 0.35 m ahead of the rear axle at axle height; box 1.3 x 0.4 x 0.08 m
           inertia. -->
      <inertial pos="0.35 0 0" mass="16" diaginertia="0.2219 2.2619 2.4667"/>
      <geom name="chassis" type="box" pos="0.45 0 0.02" size="0.65 0.15 0.04"
            rgba="0.8 0.3 0.2 1"/>
      <geom name="rear_axle" type="capsule" fromto="0 -0.2 0 0 0.2 0" size="0.02"
            rgba="0.4 0.4 0.4 1"/>
      <geom name="front_axle" type="capsule" fromto="1 -0.2 0 1 0.2 0" size="0.02"
            rgba="0.4 0.4 0.4 1"/>
      <site name="rear_axle" pos="0 0 0" size="0.02" rgba="1 1 0 1"/>
      <site name="front_axle" pos="1 0 0" size="0.02" rgba="1 1 0 1"/>
      <camera name="chase" pos="-3 0 1.4" xyaxes="0 -1 0 0.42 0 0.91" mode="track"/>

      <!-- Rear wheels at (0, +-w/2, 0), w = 0.5 m: 1 kg, spin inertia m r^2 / 2. -->
      <body name="rear_left" pos="0 0.25 0">
        <joint name="rear_left_spin" class="wheel"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.0065 0.01125 0.0065"/>
        <geom name="rear_left" class="wheel"/>
        <geom name="rear_left_tyre" class="tyre"/>
        <geom name="rear_left_hub" class="hub"/>
      </body>
      <body name="rear_right" pos="0 -0.25 0">
        <joint name="rear_right_spin" class="wheel"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.0065 0.01125 0.0065"/>
        <geom name="rear_right" class="wheel"/>
        <geom name="rear_right_tyre" class="tyre"/>
        <geom name="rear_right_hub" class="hub"/>
      </body>

      <!-- The virtual steering joint of the bicycle model at the front-axle midpoint
           (l = 1 m ahead of the rear axle): its angle is phi of eq. 5.36. -->
      <body name="steering" pos="1 0 0">
        <joint name="steer" type="hinge" axis="0 0 1" range="-0.95 0.95" armature="0.001"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom name="steering" type="box" size="0.05 0.01 0.01" pos="0.05 0 0.05"
              rgba="1 1 0 1"/>
      </body>

      <!-- Front knuckles at (l, +-w/2, 0), steering axes vertical through the wheel
           centres; each wheel 1 kg, knuckle 0.2 kg. -->
      <body name="front_left_knuckle" pos="1 0.25 0">
        <joint name="steer_left" class="knuckle"/>
        <inertial pos="0 0 0" mass="0.2" diaginertia="2e-4 2e-4 2e-4"/>
        <body name="front_left">
          <joint name="front_left_spin" class="wheel"/>
          <inertial pos="0 0 0" mass="1" diaginertia="0.0065 0.01125 0.0065"/>
          <geom name="front_left" class="wheel"/>
          <geom name="front_left_tyre" class="tyre"/>
          <geom name="front_left_hub" class="hub"/>
        </body>
      </body>
      <body name="front_right_knuckle" pos="1 -0.25 0">
        <joint name="steer_right" class="knuckle"/>
        <inertial pos="0 0 0" mass="0.2" diaginertia="2e-4 2e-4 2e-4"/>
        <body name="front_right">
          <joint name="front_right_spin" class="wheel"/>
          <inertial pos="0 0 0" mass="1" diaginertia="0.0065 0.01125 0.0065"/>
          <geom name="front_right" class="wheel"/>
          <geom name="front_right_tyre" class="tyre"/>
          <geom name="front_right_hub" class="hub"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- Open differential: the drive acts on the mean spin angle of the rear wheels and
         splits its torque equally; each wheel turns at its own speed in a curve. -->
    <fixed name="rear_differential">
      <joint joint="rear_left_spin" coef="0.5"/>
      <joint joint="rear_right_spin" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <!-- Ackermann linkage, w / (2 l) = 0.25: tan(phi_left) = tan(phi) / (1 - 0.25 tan(phi)),
         tan(phi_right) = tan(phi) / (1 + 0.25 tan(phi)), as quartics in phi fitted on
         |phi| <= 0.9 rad (angle error <= 0.33 %; turning-radius error <= 0.38 % for
         |phi| <= 0.5 rad, <= 0.76 % up to 0.9 rad). -->
    <joint name="ackermann_left" joint1="steer_left" joint2="steer"
           polycoef="0 1.003227 0.250573 0.025385 -0.073998" solref="0.001 1"/>
    <joint name="ackermann_right" joint1="steer_right" joint2="steer"
           polycoef="0 1.003227 -0.250573 0.025385 0.073998" solref="0.001 1"/>
  </equality>

  <actuator>
    <!-- v1 / r (rad/s): mean rear-wheel spin rate, velocity servo on the differential. -->
    <velocity name="drive" tendon="rear_differential" kv="40" ctrlrange="-60 60"
              forcerange="-20 20"/>
    <!-- v2 (rad/s): steering rate; a PD servo tracking the integrated rate (kp on the
         integrated setpoint, actrange = steering range) with rate feed-forward (kv). Both
         actuators take the same ctrl = v2. -->
    <intvelocity name="steer_angle" joint="steer" kp="1000" actrange="-0.9 0.9"
                 ctrlrange="-10 10"/>
    <velocity name="steer_rate" joint="steer" kv="8" ctrlrange="-10 10"/>
  </actuator>

  <sensor>
    <framepos name="rear_axle_pos" objtype="site" objname="rear_axle"/>
    <framequat name="chassis_quat" objtype="body" objname="chassis"/>
    <velocimeter name="rear_axle_vel" site="rear_axle"/>
    <jointpos name="phi" joint="steer"/>
    <jointpos name="phi_left" joint="steer_left"/>
    <jointpos name="phi_right" joint="steer_right"/>
    <jointvel name="rear_left_rate" joint="rear_left_spin"/>
    <jointvel name="rear_right_rate" joint="rear_right_spin"/>
    <actuatorvel name="drive_rate" actuator="drive"/>
  </sensor>

  <keyframe>
    <!-- At rest on the ground: the chassis settled 0.0040 mm into the soft contact and
         pitched 5.9e-8 rad nose-up (the rear carries 61 % of the weight).
         qpos = root (x y z, quaternion w x y z), rear_left_spin, rear_right_spin, steer,
         steer_left, front_left_spin, steer_right, front_right_spin;
         act = the steering servo's integrated setpoint. -->
    <key name="rest" qpos="0 0 0.1499959843 1 0 -2.971919e-08 0 0 0 0 0 0 0 0"
         qvel="0 0 0 0 0 0 0 0 0 0 0 0 0" act="0" ctrl="0 0 0"/>
  </keyframe>
</mujoco>
