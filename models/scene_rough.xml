<!--
  Rough ground: a flat floor with 160 low boxes ("rough_bump000".."rough_bump159"); the
  model loader attaches the robot (a1studio/sim/model_loader.py).
  Their place, size and height are set at run time from a seed and the
  `sim.bump_height_m` parameter (a1studio/sim/world.py); as written they are
  tiny and buried under the floor.
-->
<mujoco model="a1 rough">
  <option timestep="0.001" integrator="implicitfast"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             width="512" height="512" mark="edge" markrgb="0.8 0.8 0.8"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" friction="0.8 0.02 0.01"/>
    <replicate count="160" offset="0 0 0">
      <geom name="rough_bump" type="box" size="0.001 0.001 0.001" pos="0 0 -1" friction="0.8 0.02 0.01"
            rgba="0.45 0.4 0.35 1"/>
    </replicate>
  </worldbody>
</mujoco>
