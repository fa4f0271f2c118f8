<!--
  Hopper: a planar one-legged robot (torso, thigh, leg, foot) that learns to hop forward.

  Written for this project. It reproduces the physics of gym's hopper.xml
  (openai/gym, gym/envs/mujoco/assets/hopper.xml, MIT), and
  tests/vecenv/model_files_test.cc checks that both compile under MuJoCo 2.2.2 to the same
  model. Unlike the gym file, frames here are in local coordinates (relative to the parent
  body), so the numbers below are the gym file's global ones minus the parent body position.
  Visual extras (textures, materials) are left out.
-->
<mujoco model="hopper">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>

  <default>
    <!-- Leg joints: limited hinges with armature and damping. -->
    <joint limited="true" armature="1" damping="1" stiffness="0"/>
    <!-- Soft single-direction contacts for every geom, the floor included. -->
    <geom contype="1" conaffinity="1" condim="1" friction="1 0.005 0.0001" margin="0.001"
          solref="0.02 1" solimp="0.8 0.8 0.01" density="1000" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="200"/>
    <!-- Unactuated planar root: x slide, z slide, pitch hinge. -->
    <default class="root">
      <joint limited="false" armature="0" damping="0" stiffness="0"/>
    </default>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 1.3" dir="0 0 -1" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="20 20 0.125" condim="3"
          rgba="0.8 0.9 0.8 1"/>

    <!-- Torso, 1.25 m above the floor; its frame moves with the root joints. -->
    <body name="torso" pos="0 0 1.25">
      <camera name="track" mode="trackcom" pos="0 -3 1" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" class="root" type="slide" axis="1 0 0" pos="0 0 -1.25"/>
      <joint name="rootz" class="root" type="slide" axis="0 0 1" pos="0 0 -1.25" ref="1.25"/>
      <joint name="rooty" class="root" type="hinge" axis="0 1 0" pos="0 0 0"/>
      <geom name="torso_geom" type="capsule" fromto="0 0 0.2 0 0 -0.2" size="0.05"
            friction="0.9 0.005 0.0001"/>

      <!-- Thigh, hanging from the hip at the bottom of the torso. -->
      <body name="thigh" pos="0 0 -0.2">
        <joint name="thigh_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_geom" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.05"
              friction="0.9 0.005 0.0001"/>

        <!-- Leg (shin); the body frame sits 0.25 m below the knee. -->
        <body name="leg" pos="0 0 -0.7">
          <joint name="leg_joint" type="hinge" axis="0 -1 0" pos="0 0 0.25" range="-150 0"/>
          <geom name="leg_geom" type="capsule" fromto="0 0 0.25 0 0 -0.25" size="0.04"
                friction="0.9 0.005 0.0001"/>

          <!-- Foot, pointing forward from the ankle, with high friction. -->
          <body name="foot" pos="0.13 0 -0.35">
            <joint name="foot_joint" type="hinge" axis="0 -1 0" pos="-0.13 0 0.1" range="-45 45"/>
            <geom name="foot_geom" type="capsule" fromto="-0.26 0 0.1 0.13 0 0.1" size="0.06"
                  friction="2 0.005 0.0001"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Action order: thigh, leg, foot. -->
  <actuator>
    <motor joint="thigh_joint"/>
    <motor joint="leg_joint"/>
    <motor joint="foot_joint"/>
  </actuator>
</mujoco>
