<!--
  gaitmodes' quadruped: a free-floating trunk with compliant roll, twist and
  pitch joints, and four legs of a hip and a knee each with a foot contact.
  Lengths in metres, masses in kilograms, angles in radians. The trunk
  joints' stiffness and damping here are placeholders: gaitmodes.robot sets
  them from the preset's k and gamma (docs/robot.md). Legs: LF, RF, LH, RH
  (left is +y, forward is +x).
-->
<mujoco model="gaitmodes-quadruped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>
  <size memory="4M"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="1024"/>
  </visual>

  <default>
    <joint armature="0.005" damping="0.02"/>
    <geom contype="0" conaffinity="0" density="0" material="limb"/>
    <default class="hip">
      <joint axis="0 -1 0" range="-1.2 1.6"/>
    </default>
    <!-- The knees point inward, as a mammal's elbows and stifles do: the
         fore shins fold forward and the hind shins back, so that the legs
         mirror about the trunk's middle. -->
    <default class="knee">
      <joint axis="0 1 0" range="-2.6 0.1"/>
    </default>
    <default class="knee_hind">
      <joint axis="0 1 0" range="-0.1 2.6"/>
    </default>
    <default class="thigh">
      <geom type="capsule" size="0.018" fromto="0 0 0 0 0 -0.12" mass="0.25"/>
    </default>
    <default class="shin">
      <geom type="capsule" size="0.014" fromto="0 0 0 0 0 -0.12" mass="0.12"/>
    </default>
    <default class="ankle">
      <joint axis="0 1 0" range="-1.2 1.2" stiffness="1.5" damping="0.02" armature="0.0005"/>
    </default>
    <default class="foot">
      <geom type="box" size="0.035 0.045 0.008" pos="0 0 -0.008" mass="0.04" contype="1" conaffinity="0"
            condim="3" friction="1.0 0.02 0.002" solref="0.005 1" rgba="0.15 0.15 0.15 1"/>
    </default>
    <default class="drive">
      <position kp="80" kv="5.0" ctrlrange="-2.6 2.6" forcerange="-80 80"/>
    </default>
    <default class="trunk">
      <joint range="-0.6 0.6" stiffness="10" damping="0.5" armature="0.001"/>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.82 0.9" rgb2="0.35 0.42 0.5"
             width="64" height="64"/>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.82 0.84 0.86" rgb2="0.70 0.73 0.76"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="limb" rgba="0.55 0.58 0.62 1"/>
    <material name="fore" rgba="0.80 0.45 0.30 1"/>
    <material name="hind" rgba="0.30 0.50 0.75 1"/>
    <material name="saddle" rgba="0.45 0.70 0.45 1"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="0" conaffinity="1"
          friction="1.0 0.02 0.002"/>
    <!-- The hind half of the trunk carries the free joint. -->
    <body name="pelvis" pos="0 0 0.22">
      <freejoint name="root"/>
      <camera name="side" pos="0 -1.15 0.35" xyaxes="1 0 0 0 0.3 1" mode="trackcom"/>
      <geom name="pelvis" type="box" pos="-0.14 0 0" size="0.14 0.09 0.03" mass="3.0" material="hind"/>
      <geom name="girdle_H" type="capsule" fromto="-0.25 0.11 0 -0.25 -0.11 0" size="0.03" mass="2.0" material="hind"/>
      <site name="hip_LH" pos="-0.25 0.13 0" size="0.01"/>
      <site name="hip_RH" pos="-0.25 -0.13 0" size="0.01"/>
      <!-- The fore half: spine pitch (bound mode) and twist (trot mode). -->
      <body name="chest" pos="0 0 0">
        <joint name="pitch" class="trunk" axis="0 -1 0"/>
        <joint name="twist" class="trunk" axis="1 0 0"/>
        <geom name="chest" type="box" pos="0.14 0 0" size="0.14 0.09 0.03" mass="3.0" material="fore"/>
        <geom name="girdle_F" type="capsule" fromto="0.25 0.11 0 0.25 -0.11 0" size="0.03" mass="2.0" material="fore"/>
        <site name="hip_LF" pos="0.25 0.13 0" size="0.01"/>
        <site name="hip_RF" pos="0.25 -0.13 0" size="0.01"/>
        <body name="thigh_LF" pos="0.25 0.13 0">
          <joint name="hip_LF" class="hip"/>
          <geom class="thigh"/>
          <body name="shin_LF" pos="0 0 -0.12">
            <joint name="knee_LF" class="knee"/>
            <geom class="shin"/>
            <body name="foot_LF" pos="0 0 -0.12">
              <joint name="ankle_LF" class="ankle"/>
              <geom name="foot_LF" class="foot"/>
              <site name="foot_LF" pos="0 0 -0.008" type="box" size="0.04 0.05 0.02"/>
            </body>
          </body>
        </body>
        <body name="thigh_RF" pos="0.25 -0.13 0">
          <joint name="hip_RF" class="hip"/>
          <geom class="thigh"/>
          <body name="shin_RF" pos="0 0 -0.12">
            <joint name="knee_RF" class="knee"/>
            <geom class="shin"/>
            <body name="foot_RF" pos="0 0 -0.12">
              <joint name="ankle_RF" class="ankle"/>
              <geom name="foot_RF" class="foot"/>
              <site name="foot_RF" pos="0 0 -0.008" type="box" size="0.04 0.05 0.02"/>
            </body>
          </body>
        </body>
      </body>
      <!-- A mass slung on the roll axis (pace mode), at the trunk's middle. -->
      <body name="saddle" pos="0 0 0">
        <joint name="roll" class="trunk" axis="1 0 0"/>
        <geom name="saddle" type="box" size="0.11 0.07 0.015" mass="0.01" material="saddle"/>
      </body>
      <body name="thigh_LH" pos="-0.25 0.13 0">
        <joint name="hip_LH" class="hip"/>
        <geom class="thigh"/>
        <body name="shin_LH" pos="0 0 -0.12">
          <joint name="knee_LH" class="knee_hind"/>
          <geom class="shin"/>
          <body name="foot_LH" pos="0 0 -0.12">
            <joint name="ankle_LH" class="ankle"/>
            <geom name="foot_LH" class="foot"/>
            <site name="foot_LH" pos="0 0 -0.008" type="box" size="0.04 0.05 0.02"/>
          </body>
        </body>
      </body>
      <body name="thigh_RH" pos="-0.25 -0.13 0">
        <joint name="hip_RH" class="hip"/>
        <geom class="thigh"/>
        <body name="shin_RH" pos="0 0 -0.12">
          <joint name="knee_RH" class="knee_hind"/>
          <geom class="shin"/>
          <body name="foot_RH" pos="0 0 -0.12">
            <joint name="ankle_RH" class="ankle"/>
            <geom name="foot_RH" class="foot"/>
            <site name="foot_RH" pos="0 0 -0.008" type="box" size="0.04 0.05 0.02"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="hip_LF" joint="hip_LF" class="drive"/>
    <position name="knee_LF" joint="knee_LF" class="drive"/>
    <position name="hip_RF" joint="hip_RF" class="drive"/>
    <position name="knee_RF" joint="knee_RF" class="drive"/>
    <position name="hip_LH" joint="hip_LH" class="drive"/>
    <position name="knee_LH" joint="knee_LH" class="drive"/>
    <position name="hip_RH" joint="hip_RH" class="drive"/>
    <position name="knee_RH" joint="knee_RH" class="drive"/>
  </actuator>

  <sensor>
    <touch name="touch_LF" site="foot_LF"/>
    <touch name="touch_RF" site="foot_RF"/>
    <touch name="touch_LH" site="foot_LH"/>
    <touch name="touch_RH" site="foot_RH"/>
  </sensor>
</mujoco>
