<!--
  Walker2d: a planar biped (torso with two legs of thigh, leg and foot) that learns to walk
  forward.

  Written for this project. It reproduces the physics of gym's walker2d.xml
  (openai/gym, gym/envs/mujoco/assets/walker2d.xml, MIT), and
  tests/vecenv/model_files_test.cc checks that both compile under MuJoCo 2.2.2 to the same
  model. Unlike the gym file, frames here are in local coordinates (relative to the parent
  body), so the numbers below are the gym file's global ones minus the parent body position.
  The two legs are identical except for colour and the friction of the feet (right 0.9,
  left 1.9, as in gym). Visual extras (textures, materials) are left out.
-->
<mujoco model="walker2d">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>

  <default>
    <!-- Leg joints: limited hinges with light armature and damping. -->
    <joint limited="true" armature="0.01" damping="0.1" stiffness="0"/>
    <!-- Body geoms collide with the floor only (conaffinity 0), with 3D friction. -->
    <geom contype="1" conaffinity="0" condim="3" friction="0.7 0.1 0.1" density="1000"
          rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="100"/>
    <!-- Unactuated planar root: x slide, z slide, pitch hinge. -->
    <default class="root">
      <joint limited="false" armature="0" damping="0" stiffness="0"/>
    </default>
    <default class="left_leg">
      <geom rgba="0.7 0.3 0.6 1"/>
    </default>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 1.3" dir="0 0 -1" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1"
          rgba="0.8 0.9 0.8 1"/>

    <!-- Torso, 1.25 m above the floor; its frame moves with the root joints. -->
    <body name="torso" pos="0 0 1.25">
      <camera name="track" mode="trackcom" pos="0 -3 1" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" class="root" type="slide" axis="1 0 0" pos="0 0 -1.25"/>
      <joint name="rootz" class="root" type="slide" axis="0 0 1" pos="0 0 -1.25" ref="1.25"/>
      <joint name="rooty" class="root" type="hinge" axis="0 1 0" pos="0 0 0"/>
      <geom name="torso_geom" type="capsule" fromto="0 0 0.2 0 0 -0.2" size="0.05"
            friction="0.9 0.1 0.1"/>

      <!-- Right leg: thigh, leg (shin; frame 0.25 m below the knee), foot. -->
      <body name="thigh" pos="0 0 -0.2">
        <joint name="thigh_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_geom" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.05"
              friction="0.9 0.1 0.1"/>
        <body name="leg" pos="0 0 -0.7">
          <joint name="leg_joint" type="hinge" axis="0 -1 0" pos="0 0 0.25" range="-150 0"/>
          <geom name="leg_geom" type="capsule" fromto="0 0 0.25 0 0 -0.25" size="0.04"
                friction="0.9 0.1 0.1"/>
          <body name="foot" pos="0.2 0 -0.35">
            <joint name="foot_joint" type="hinge" axis="0 -1 0" pos="-0.2 0 0.1" range="-45 45"/>
            <geom name="foot_geom" type="capsule" fromto="-0.2 0 0.1 0 0 0.1" size="0.06"
                  friction="0.9 0.1 0.1"/>
          </body>
        </body>
      </body>

      <!-- Left leg: the same figure, with a grippier foot. -->
      <body name="thigh_left" pos="0 0 -0.2">
        <joint name="thigh_left_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_left_geom" class="left_leg" type="capsule" fromto="0 0 0 0 0 -0.45"
              size="0.05" friction="0.9 0.1 0.1"/>
        <body name="leg_left" pos="0 0 -0.7">
          <joint name="leg_left_joint" type="hinge" axis="0 -1 0" pos="0 0 0.25" range="-150 0"/>
          <geom name="leg_left_geom" class="left_leg" type="capsule" fromto="0 0 0.25 0 0 -0.25"
                size="0.04" friction="0.9 0.1 0.1"/>
          <body name="foot_left" pos="0.2 0 -0.35">
            <joint name="foot_left_joint" type="hinge" axis="0 -1 0" pos="-0.2 0 0.1"
                   range="-45 45"/>
            <geom name="foot_left_geom" class="left_leg" type="capsule" fromto="-0.2 0 0.1 0 0 0.1"
                  size="0.06" friction="1.9 0.1 0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Action order: right thigh, leg, foot, then left thigh, leg, foot. -->
  <actuator>
    <motor joint="thigh_joint"/>
    <motor joint="leg_joint"/>
    <motor joint="foot_joint"/>
    <motor joint="thigh_left_joint"/>
    <motor joint="leg_left_joint"/>
    <motor joint="foot_left_joint"/>
  </actuator>
</mujoco>
