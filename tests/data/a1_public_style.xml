<!--
  A test robot for A1 Studio's model loader, written for this project from
  Unitree's published A1 figures (link offsets 0.1805 / 0.047 / 0.0838 m,
  masses, centres of mass, inertias) in the conventions of the public MuJoCo
  A1 descriptions: mesh visuals (the mesh files are deliberately absent),
  primitive collision geoms, a separate foot body, position actuators with a
  stiffness, its own sensor names and a sensor on an actuator, a floor, a
  keyframe and a 2 ms timestep of its own, heavier joint damping and
  friction. The loader must turn it into the studio's torque-driven A1.
-->
<mujoco model="a1 public style">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>
  <option timestep="0.002" iterations="50"/>

  <asset>
    <mesh name="trunk_mesh" file="trunk.obj"/>
    <mesh name="hip_mesh" file="hip.obj"/>
    <mesh name="thigh_mesh" file="thigh.obj"/>
    <mesh name="thigh_mirror_mesh" file="thigh_mirror.obj"/>
    <mesh name="calf_mesh" file="calf.obj"/>
  </asset>

  <default>
    <default class="a1">
      <joint damping="1.0" armature="0.01" frictionloss="0.2"/>
      <position kp="60" kv="1.5" forcerange="-33.5 33.5"/>
      <default class="abduction">
        <joint axis="1 0 0" range="-0.8029 0.8029"/>
        <position ctrlrange="-0.8 0.8"/>
      </default>
      <default class="thigh">
        <joint axis="0 1 0" range="-1.0472 4.1888"/>
        <position ctrlrange="-1.0 4.1"/>
      </default>
      <default class="calf">
        <joint axis="0 1 0" range="-2.6965 -0.9163"/>
        <position ctrlrange="-2.69 -0.92"/>
      </default>
      <default class="visual">
        <geom type="mesh" contype="0" conaffinity="0" group="2" density="0" rgba="0.2 0.2 0.2 1"/>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="1" group="3"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.02" contype="1" conaffinity="1" condim="3" friction="0.9 0.02 0.01"
              group="3"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 0 2" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="5 5 0.1" rgba="0.5 0.5 0.5 1"/>
    <body name="trunk" pos="0 0 0.35" childclass="a1">
      <freejoint name="floating_base"/>
      <inertial pos="0.012731 0.002186 0.000515" mass="4.713"
                fullinertia="0.01683993 0.056579028 0.064713601 8.3902e-05 0.000597679 2.5134e-05"/>
      <geom class="visual" mesh="trunk_mesh"/>
      <geom class="collision" type="box" size="0.1335 0.097 0.057"/>
      <site name="imu" pos="0.01 0 0.03"/>

      <body name="FR_hip" pos="0.1805 -0.047 0">
        <inertial pos="-0.003311 -0.000635 3.1e-05" mass="0.696" fullinertia="4.69246e-4 8.0749e-4 5.52929e-4 9.409e-6 -3.42e-7 4.66e-7"/>
        <joint name="FR_hip_joint" class="abduction"/>
        <geom class="visual" mesh="hip_mesh"/>
        <geom class="collision" type="cylinder" size="0.046 0.02" quat="0.707107 0.707107 0 0"/>
        <body name="FR_thigh" pos="0 -0.0838 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013" fullinertia="5.529065e-3 5.139339e-3 1.367788e-3 -4.825e-6 3.43869e-4 -2.2448e-5"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom class="visual" mesh="thigh_mirror_mesh"/>
          <geom class="collision" type="box" size="0.1 0.01225 0.017" pos="0 0 -0.1" quat="0.707107 0 0.707107 0"/>
          <body name="FR_calf" pos="0 0 -0.2">
            <inertial pos="0.006435 0 -0.107388" mass="0.166" fullinertia="2.997972e-3 3.014022e-3 3.2426e-5 0 -1.41163e-4 0"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom class="visual" mesh="calf_mesh"/>
            <geom class="collision" type="box" size="0.1 0.008 0.008" pos="0 0 -0.1" quat="0.707107 0 0.707107 0"/>
            <body name="FR_foot" pos="0 0 -0.2">
              <inertial pos="0 0 0" mass="0.06" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
              <geom class="foot"/>
            </body>
          </body>
        </body>
      </body>
      <body name="FL_hip" pos="0.1805 0.047 0">
        <inertial pos="-0.003311 0.000635 3.1e-05" mass="0.696" fullinertia="4.69246e-4 8.0749e-4 5.52929e-4 -9.409e-6 -3.42e-7 -4.66e-7"/>
        <joint name="FL_hip_joint" class="abduction"/>
        <geom class="visual" mesh="hip_mesh"/>
        <geom class="collision" type="cylinder" size="0.046 0.02" quat="0.707107 0.707107 0 0"/>
        <body name="FL_thigh" pos="0 0.0838 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013" fullinertia="5.529065e-3 5.139339e-3 1.367788e-3 4.825e-6 3.43869e-4 2.2448e-5"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom class="visual" mesh="thigh_mesh"/>
          <geom class="collision" type="box" size="0.1 0.01225 0.017" pos="0 0 -0.1" quat="0.707107 0 0.707107 0"/>
          <body name="FL_calf" pos="0 0 -0.2">
            <inertial pos="0.006435 0 -0.107388" mass="0.166" fullinertia="2.997972e-3 3.014022e-3 3.2426e-5 0 -1.41163e-4 0"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom class="visual" mesh="calf_mesh"/>
            <geom class="collision" type="box" size="0.1 0.008 0.008" pos="0 0 -0.1" quat="0.707107 0 0.707107 0"/>
            <body name="FL_foot" pos="0 0 -0.2">
              <inertial pos="0 0 0" mass="0.06" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
              <geom class="foot"/>
            </body>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.1805 -0.047 0">
        <inertial pos="0.003311 -0.000635 3.1e-05" mass="0.696" fullinertia="4.69246e-4 8.0749e-4 5.52929e-4 -9.409e-6 3.42e-7 4.66e-7"/>
        <joint name="RR_hip_joint" class="abduction"/>
        <geom class="visual" mesh="hip_mesh"/>
        <geom class="collision" type="cylinder" size="0.046 0.02" quat="0.707107 0.707107 0 0"/>
        <body name="RR_thigh" pos="0 -0.0838 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013" fullinertia="5.529065e-3 5.139339e-3 1.367788e-3 -4.825e-6 3.43869e-4 -2.2448e-5"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom class="visual" mesh="thigh_mirror_mesh"/>
          <geom class="collision" type="box" size="0.1 0.01225 0.017" pos="0 0 -0.1" quat="0.707107 0 0.707107 0"/>
          <body name="RR_calf" pos="0 0 -0.2">
            <inertial pos="0.006435 0 -0.107388" mass="0.166" fullinertia="2.997972e-3 3.014022e-3 3.2426e-5 0 -1.41163e-4 0"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom class="visual" mesh="calf_mesh"/>
            <geom class="collision" type="box" size="0.1 0.008 0.008" pos="0 0 -0.1" quat="0.707107 0 0.707107 0"/>
            <body name="RR_foot" pos="0 0 -0.2">
              <inertial pos="0 0 0" mass="0.06" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
              <geom class="foot"/>
            </body>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.1805 0.047 0">
        <inertial pos="0.003311 0.000635 3.1e-05" mass="0.696" fullinertia="4.69246e-4 8.0749e-4 5.52929e-4 9.409e-6 3.42e-7 -4.66e-7"/>
        <joint name="RL_hip_joint" class="abduction"/>
        <geom class="visual" mesh="hip_mesh"/>
        <geom class="collision" type="cylinder" size="0.046 0.02" quat="0.707107 0.707107 0 0"/>
        <body name="RL_thigh" pos="0 0.0838 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013" fullinertia="5.529065e-3 5.139339e-3 1.367788e-3 4.825e-6 3.43869e-4 2.2448e-5"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom class="visual" mesh="thigh_mesh"/>
          <geom class="collision" type="box" size="0.1 0.01225 0.017" pos="0 0 -0.1" quat="0.707107 0 0.707107 0"/>
          <body name="RL_calf" pos="0 0 -0.2">
            <inertial pos="0.006435 0 -0.107388" mass="0.166" fullinertia="2.997972e-3 3.014022e-3 3.2426e-5 0 -1.41163e-4 0"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom class="visual" mesh="calf_mesh"/>
            <geom class="collision" type="box" size="0.1 0.008 0.008" pos="0 0 -0.1" quat="0.707107 0 0.707107 0"/>
            <body name="RL_foot" pos="0 0 -0.2">
              <inertial pos="0 0 0" mass="0.06" diaginertia="9.6e-6 9.6e-6 9.6e-6"/>
              <geom class="foot"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position class="abduction" name="FR_hip" joint="FR_hip_joint"/>
    <position class="thigh" name="FR_thigh" joint="FR_thigh_joint"/>
    <position class="calf" name="FR_calf" joint="FR_calf_joint"/>
    <position class="abduction" name="FL_hip" joint="FL_hip_joint"/>
    <position class="thigh" name="FL_thigh" joint="FL_thigh_joint"/>
    <position class="calf" name="FL_calf" joint="FL_calf_joint"/>
    <position class="abduction" name="RR_hip" joint="RR_hip_joint"/>
    <position class="thigh" name="RR_thigh" joint="RR_thigh_joint"/>
    <position class="calf" name="RR_calf" joint="RR_calf_joint"/>
    <position class="abduction" name="RL_hip" joint="RL_hip_joint"/>
    <position class="thigh" name="RL_thigh" joint="RL_thigh_joint"/>
    <position class="calf" name="RL_calf" joint="RL_calf_joint"/>
  </actuator>

  <sensor>
    <framequat name="body_orientation" objtype="site" objname="imu"/>
    <gyro name="body_gyro" site="imu"/>
    <actuatorpos name="FR_hip_position" actuator="FR_hip"/>
    <jointpos name="FR_calf_angle" joint="FR_calf_joint"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0.27 1 0 0 0 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8"
         ctrl="0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8"/>
  </keyframe>
</mujoco>
