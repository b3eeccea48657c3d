<!--
  The A1 before an uneven slope, like the paper's simulation: 1.6 m of flat
  ground, a 12 degree ramp rising 0.48 m over 2.3 m with small obstacles
  (1-2.5 cm boards and bumps) on it, then a plateau. Boxes only.
-->
<mujoco model="a1 slope">
  <compiler angle="radian"/>  <!-- the euler angles below are in radians; the A1 is attached to this scene, its compiler settings do not reach here -->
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
  <default>
    <default class="terrain">
      <geom type="box" friction="0.8 0.02 0.01" rgba="0.45 0.4 0.35 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" friction="0.8 0.02 0.01"/>
    <!-- ramp: 12 degrees, starts near x = 1.5 m; top surface meets the floor near x = 1.62 m -->
    <geom name="ramp" class="terrain" pos="2.7 0 0.1275" euler="0 -0.20944 0" size="1.227 1.0 0.1"/>
    <geom name="plateau" class="terrain" pos="5.38 0 0.38" size="1.5 1.0 0.1"/>
    <!-- obstacles on the ramp, each sitting on the ramp surface -->
    <geom name="board_1" class="terrain" pos="2.10 0.10 0.107" euler="0 -0.20944 0" size="0.03 0.25 0.01"/>
    <geom name="board_2" class="terrain" pos="2.55 -0.15 0.2039" euler="0 -0.20944 0" size="0.04 0.2 0.0125"/>
    <geom name="bump_1" class="terrain" pos="2.95 0.12 0.2877" euler="0.1 -0.20944 0" size="0.06 0.06 0.01"/>
    <geom name="board_3" class="terrain" pos="3.35 0.0 0.3727" euler="0 -0.20944 0" size="0.03 0.3 0.01"/>
    <geom name="bump_2" class="terrain" pos="3.60 -0.10 0.4271" euler="-0.1 -0.20944 0.3" size="0.05 0.05 0.0125"/>
  </worldbody>
</mujoco>
