<mujoco model="lane_change scene">
  <include file="lane_change.xml"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality offsamples="0"/>
    <map zfar="500"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.25 0.27" rgb2="0.2 0.2 0.22"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="30 10" reflectance="0"/>
  </asset>
  <default>
    <default class="marking">
      <geom type="box" contype="0" conaffinity="0" rgba="0.95 0.95 0.9 1"/>
    </default>
  </default>
  <worldbody>
    <light name="sun" pos="45 0 60" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" pos="45 2.5 0" size="70 25 0.1" material="grid"
          contype="0" conaffinity="0"/>
    <!-- Lane markings: the start lane is centred on y = 0, the target lane on y = 5 m
         (y_E(3) = 5 m, l. 2620). -->
    <geom name="edge_right" class="marking" pos="45 -2.5 0.005" size="55 0.08 0.005"/>
    <geom name="divider" class="marking" pos="45 2.5 0.005" size="55 0.05 0.005"/>
    <geom name="edge_left" class="marking" pos="45 7.5 0.005" size="55 0.08 0.005"/>
    <camera name="lane" pos="45 -60 40" xyaxes="1 0 0 0 0.539 0.842"/>
    <camera name="start" pos="-15 -12 8" xyaxes="0.62 -0.78 0 0.3 0.24 0.92"/>
  </worldbody>
</mujoco>
