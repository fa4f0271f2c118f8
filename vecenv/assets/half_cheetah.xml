<!--
  HalfCheetah: a planar cat-like runner (torso with head, back leg and front leg of thigh,
  shin and foot) that learns to run forward.

  Written for this project. It reproduces the physics of gym's half_cheetah.xml
  (openai/gym, gym/envs/mujoco/assets/half_cheetah.xml, MIT), and
  tests/vecenv/model_files_test.cc checks that both compile under MuJoCo 2.2.2 to the same
  model. Angles are in radians. The total mass is rescaled to 14 kg by the compiler
  (settotalmass), so geom densities only set the mass distribution. Visual extras (textures,
  materials) are left out.

  qpos/qvel order: rootx, rootz, rooty, bthigh, bshin, bfoot, fthigh, fshin, ffoot.
-->
<mujoco model="cheetah">
  <compiler angle="radian" inertiafromgeom="true" settotalmass="14"/>
  <option timestep="0.01" gravity="0 0 -9.81"/>
  <!-- Kept from gym: a large solver stack and one user value per geom (all zero). -->
  <size nstack="300000" nuser_geom="1"/>

  <default>
    <!-- Leg joints: limited, sprung hinges with soft limits; each sets its own stiffness
         and damping below. -->
    <joint limited="true" armature="0.1" damping="0.01" stiffness="8"
           solreflimit="0.02 1" solimplimit="0 0.8 0.03"/>
    <!-- Body geoms collide with the floor only (conaffinity 0), with soft contacts. -->
    <geom contype="1" conaffinity="0" condim="3" friction="0.4 0.1 0.1" solref="0.02 1"
          solimp="0 0.8 0.01" density="1000" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
    <!-- Unactuated planar root: x slide, z slide, pitch hinge (no spring, no limit). -->
    <default class="root">
      <joint limited="false" armature="0" damping="0" stiffness="0"/>
    </default>
    <default class="lower_leg">
      <geom rgba="0.9 0.6 0.6 1"/>
    </default>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 1.3" dir="0 0 -1" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1"
          rgba="0.8 0.9 0.8 1"/>

    <!-- Torso: a horizontal capsule with a head tilted up at the front. -->
    <body name="torso" pos="0 0 0.7">
      <camera name="track" mode="trackcom" pos="0 -3 0.3" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" class="root" type="slide" axis="1 0 0" pos="0 0 0"/>
      <joint name="rootz" class="root" type="slide" axis="0 0 1" pos="0 0 0"/>
      <joint name="rooty" class="root" type="hinge" axis="0 1 0" pos="0 0 0"/>
      <geom name="torso" type="capsule" fromto="-0.5 0 0 0.5 0 0" size="0.046"/>
      <geom name="head" type="capsule" pos="0.6 0 0.1" axisangle="0 1 0 0.87" size="0.046 0.15"/>

      <!-- Back leg: thigh at the rear end of the torso, then shin and foot. -->
      <body name="bthigh" pos="-0.5 0 0">
        <joint name="bthigh" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.52 1.05"
               stiffness="240" damping="6"/>
        <geom name="bthigh" type="capsule" pos="0.1 0 -0.13" axisangle="0 1 0 -3.8"
              size="0.046 0.145"/>
        <body name="bshin" pos="0.16 0 -0.25">
          <joint name="bshin" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.785 0.785"
                 stiffness="180" damping="4.5"/>
          <geom name="bshin" class="lower_leg" type="capsule" pos="-0.14 0 -0.07"
                axisangle="0 1 0 -2.03" size="0.046 0.15"/>
          <body name="bfoot" pos="-0.28 0 -0.14">
            <joint name="bfoot" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.4 0.785"
                   stiffness="120" damping="3"/>
            <geom name="bfoot" class="lower_leg" type="capsule" pos="0.03 0 -0.097"
                  axisangle="0 1 0 -0.27" size="0.046 0.094"/>
          </body>
        </body>
      </body>

      <!-- Front leg: thigh at the front end of the torso, then shin and foot. -->
      <body name="fthigh" pos="0.5 0 0">
        <joint name="fthigh" type="hinge" axis="0 1 0" pos="0 0 0" range="-1 0.7"
               stiffness="180" damping="4.5"/>
        <geom name="fthigh" type="capsule" pos="-0.07 0 -0.12" axisangle="0 1 0 0.52"
              size="0.046 0.133"/>
        <body name="fshin" pos="-0.14 0 -0.24">
          <joint name="fshin" type="hinge" axis="0 1 0" pos="0 0 0" range="-1.2 0.87"
                 stiffness="120" damping="3"/>
          <geom name="fshin" class="lower_leg" type="capsule" pos="0.065 0 -0.09"
                axisangle="0 1 0 -0.6" size="0.046 0.106"/>
          <body name="ffoot" pos="0.13 0 -0.18">
            <joint name="ffoot" type="hinge" axis="0 1 0" pos="0 0 0" range="-0.5 0.5"
                   stiffness="60" damping="1.5"/>
            <geom name="ffoot" class="lower_leg" type="capsule" pos="0.045 0 -0.07"
                  axisangle="0 1 0 -0.6" size="0.046 0.07"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Action order: back thigh, shin, foot, then front thigh, shin, foot. -->
  <actuator>
    <motor name="bthigh" joint="bthigh" gear="120"/>
    <motor name="bshin" joint="bshin" gear="90"/>
    <motor name="bfoot" joint="bfoot" gear="60"/>
    <motor name="fthigh" joint="fthigh" gear="120"/>
    <motor name="fshin" joint="fshin" gear="60"/>
    <motor name="ffoot" joint="ffoot" gear="30"/>
  </actuator>
</mujoco>
