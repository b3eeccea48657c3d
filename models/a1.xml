<!--
  Unitree A1 written for A1 Studio from the published physical figures
  (masses, centres of mass, inertias, link lengths, joint limits and actuator
  limits). Primitive geometry only; no mesh or model file from elsewhere.

  Frames: trunk x forward, y left, z up. Legs and joints are ordered
  FR, FL, RR, RL x (hip abduction about x, thigh about y, calf about y),
  index 0..11, Unitree's order. Actuators are torque motors (N m at the joint).

  Inertias are full tensors (fullinertia: ixx iyy izz ixy ixz iyz, kg m^2, about
  each link's centre of mass, in the link's frame) with the products of inertia
  of Unitree's published A1 description, mirrored per leg (left legs flip ixy and
  iyz and the COM's y; rear hips flip ixy and ixz and the COM's x). The thigh's
  COM sits 22 mm inboard: +0.022327 m on the right legs, -0.022327 m on the left.
  The calf is the published calf (0.166 kg) and foot (0.06 kg) as one rigid
  link: 0.226 kg, COM and inertia combined by the parallel-axis theorem (its
  principal moments are 3.40e-3, 3.39e-3, 3.5e-5 kg m^2).

  The studio loads this file like any other A1 description
  (a1studio.sim.model_loader): it adds the payload body on the trunk's back,
  the push sites, the stand keyframe and the scene around it.
-->
<mujoco model="a1">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="a1">
      <joint damping="0.05" armature="0.01" frictionloss="0.05"/>
      <geom contype="0" conaffinity="0" group="2" rgba="0.25 0.25 0.28 1"/>
      <motor ctrlrange="-33.5 33.5"/>
      <default class="abduction">
        <joint axis="1 0 0" range="-0.8029 0.8029"/>
      </default>
      <default class="thigh">
        <joint axis="0 1 0" range="-1.0472 4.1888"/>
      </default>
      <default class="calf">
        <joint axis="0 1 0" range="-2.6965 -0.9163"/>
      </default>
      <default class="collision">
        <geom contype="2" conaffinity="1" group="3" rgba="0.8 0.3 0.3 0.3"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.02" contype="2" conaffinity="1" condim="3"
              friction="0.8 0.02 0.01" group="2" rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.30" childclass="a1">
      <freejoint name="root"/>
      <inertial pos="0 0.0041 -0.0005" mass="4.713"
                fullinertia="0.0158533 0.0377999 0.0456542 -3.66e-5 -6.11e-5 -2.75e-5"/>
      <geom name="trunk_visual" type="box" size="0.1335 0.097 0.057" rgba="0.55 0.55 0.6 1"/>
      <geom name="trunk_collision" class="collision" type="box" size="0.1335 0.097 0.057"/>
      <site name="imu" pos="0 0 0" size="0.01"/>

      <body name="FR_hip" pos="0.183 -0.047 0">
        <inertial pos="-0.003311 -0.000635 3.1e-05" mass="0.696"
                  fullinertia="4.69246e-4 8.0749e-4 5.52929e-4 9.409e-6 -3.42e-7 4.66e-7"/>
        <joint name="FR_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.046 0.02" euler="1.5708 0 0"/>
        <body name="FR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013"
                    fullinertia="5.529065e-3 5.139339e-3 1.367788e-3 -4.825e-6 3.43869e-4 -2.2448e-5"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom type="capsule" size="0.018" fromto="0 0 0 0 0 -0.2"/>
          <body name="FR_calf" pos="0 0 -0.2">
            <inertial pos="0.0047266 0 -0.1319753" mass="0.226"
                      fullinertia="3.3855665e-3 3.4034414e-3 4.3850938e-5 0 -1.6742735e-4 0"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <geom name="FR_foot" class="foot" pos="0 0 -0.2"/>
            <site name="FR_foot" pos="0 0 -0.2" size="0.025" type="sphere" rgba="0 0 0 0"/>
          </body>
        </body>
      </body>

      <body name="FL_hip" pos="0.183 0.047 0">
        <inertial pos="-0.003311 0.000635 3.1e-05" mass="0.696"
                  fullinertia="4.69246e-4 8.0749e-4 5.52929e-4 -9.409e-6 -3.42e-7 -4.66e-7"/>
        <joint name="FL_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.046 0.02" euler="1.5708 0 0"/>
        <body name="FL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013"
                    fullinertia="5.529065e-3 5.139339e-3 1.367788e-3 4.825e-6 3.43869e-4 2.2448e-5"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom type="capsule" size="0.018" fromto="0 0 0 0 0 -0.2"/>
          <body name="FL_calf" pos="0 0 -0.2">
            <inertial pos="0.0047266 0 -0.1319753" mass="0.226"
                      fullinertia="3.3855665e-3 3.4034414e-3 4.3850938e-5 0 -1.6742735e-4 0"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <geom name="FL_foot" class="foot" pos="0 0 -0.2"/>
            <site name="FL_foot" pos="0 0 -0.2" size="0.025" type="sphere" rgba="0 0 0 0"/>
          </body>
        </body>
      </body>

      <body name="RR_hip" pos="-0.183 -0.047 0">
        <inertial pos="0.003311 -0.000635 3.1e-05" mass="0.696"
                  fullinertia="4.69246e-4 8.0749e-4 5.52929e-4 -9.409e-6 3.42e-7 4.66e-7"/>
        <joint name="RR_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.046 0.02" euler="1.5708 0 0"/>
        <body name="RR_thigh" pos="0 -0.08505 0">
          <inertial pos="-0.003237 0.022327 -0.027326" mass="1.013"
                    fullinertia="5.529065e-3 5.139339e-3 1.367788e-3 -4.825e-6 3.43869e-4 -2.2448e-5"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom type="capsule" size="0.018" fromto="0 0 0 0 0 -0.2"/>
          <body name="RR_calf" pos="0 0 -0.2">
            <inertial pos="0.0047266 0 -0.1319753" mass="0.226"
                      fullinertia="3.3855665e-3 3.4034414e-3 4.3850938e-5 0 -1.6742735e-4 0"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <geom name="RR_foot" class="foot" pos="0 0 -0.2"/>
            <site name="RR_foot" pos="0 0 -0.2" size="0.025" type="sphere" rgba="0 0 0 0"/>
          </body>
        </body>
      </body>

      <body name="RL_hip" pos="-0.183 0.047 0">
        <inertial pos="0.003311 0.000635 3.1e-05" mass="0.696"
                  fullinertia="4.69246e-4 8.0749e-4 5.52929e-4 9.409e-6 3.42e-7 -4.66e-7"/>
        <joint name="RL_hip_joint" class="abduction"/>
        <geom type="cylinder" size="0.046 0.02" euler="1.5708 0 0"/>
        <body name="RL_thigh" pos="0 0.08505 0">
          <inertial pos="-0.003237 -0.022327 -0.027326" mass="1.013"
                    fullinertia="5.529065e-3 5.139339e-3 1.367788e-3 4.825e-6 3.43869e-4 2.2448e-5"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom type="capsule" size="0.018" fromto="0 0 0 0 0 -0.2"/>
          <body name="RL_calf" pos="0 0 -0.2">
            <inertial pos="0.0047266 0 -0.1319753" mass="0.226"
                      fullinertia="3.3855665e-3 3.4034414e-3 4.3850938e-5 0 -1.6742735e-4 0"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"/>
            <geom name="RL_foot" class="foot" pos="0 0 -0.2"/>
            <site name="RL_foot" pos="0 0 -0.2" size="0.025" type="sphere" rgba="0 0 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor class="a1" name="FR_hip" joint="FR_hip_joint"/>
    <motor class="a1" name="FR_thigh" joint="FR_thigh_joint"/>
    <motor class="a1" name="FR_calf" joint="FR_calf_joint"/>
    <motor class="a1" name="FL_hip" joint="FL_hip_joint"/>
    <motor class="a1" name="FL_thigh" joint="FL_thigh_joint"/>
    <motor class="a1" name="FL_calf" joint="FL_calf_joint"/>
    <motor class="a1" name="RR_hip" joint="RR_hip_joint"/>
    <motor class="a1" name="RR_thigh" joint="RR_thigh_joint"/>
    <motor class="a1" name="RR_calf" joint="RR_calf_joint"/>
    <motor class="a1" name="RL_hip" joint="RL_hip_joint"/>
    <motor class="a1" name="RL_thigh" joint="RL_thigh_joint"/>
    <motor class="a1" name="RL_calf" joint="RL_calf_joint"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <touch name="FR_touch" site="FR_foot"/>
    <touch name="FL_touch" site="FL_foot"/>
    <touch name="RR_touch" site="RR_foot"/>
    <touch name="RL_touch" site="RL_foot"/>
    <jointactuatorfrc name="FR_hip_tau" joint="FR_hip_joint"/>
    <jointactuatorfrc name="FR_thigh_tau" joint="FR_thigh_joint"/>
    <jointactuatorfrc name="FR_calf_tau" joint="FR_calf_joint"/>
    <jointactuatorfrc name="FL_hip_tau" joint="FL_hip_joint"/>
    <jointactuatorfrc name="FL_thigh_tau" joint="FL_thigh_joint"/>
    <jointactuatorfrc name="FL_calf_tau" joint="FL_calf_joint"/>
    <jointactuatorfrc name="RR_hip_tau" joint="RR_hip_joint"/>
    <jointactuatorfrc name="RR_thigh_tau" joint="RR_thigh_joint"/>
    <jointactuatorfrc name="RR_calf_tau" joint="RR_calf_joint"/>
    <jointactuatorfrc name="RL_hip_tau" joint="RL_hip_joint"/>
    <jointactuatorfrc name="RL_thigh_tau" joint="RL_thigh_joint"/>
    <jointactuatorfrc name="RL_calf_tau" joint="RL_calf_joint"/>
  </sensor>
</mujoco>
