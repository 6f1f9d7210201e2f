<mujoco model="tora scene">
  <include file="tora.xml"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality offsamples="0"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0"/>
  </asset>
  <worldbody>
    <light name="top" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="3 3 0.1" material="grid" contype="0" conaffinity="0"/>
    <camera name="top" pos="0 0 4" xyaxes="1 0 0 0 1 0"/>
    <camera name="oblique" pos="0 -3.2 2.4" xyaxes="1 0 0 0 0.6 0.8"/>
  </worldbody>
</mujoco>
