<!--
  Ant: a four-legged robot (spherical torso on a free joint, each leg a hip link and an ankle
  link) that learns to walk forward.

  Written for this project. It reproduces the physics of gym's ant.xml
  (openai/gym, gym/envs/mujoco/assets/ant.xml, MIT), and tests/vecenv/model_files_test.cc
  checks that both compile under MuJoCo 2.2.2 to the same model. The ankle bodies and the
  actuators are unnamed, as in gym. Visual extras (textures, materials) are left out; so is
  gym's unused custom "init_qpos" numeric.
-->
<mujoco model="ant">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4"/>

  <default>
    <!-- Leg joints: limited hinges with armature and damping. -->
    <joint limited="true" armature="1" damping="1" stiffness="0"/>
    <!-- Light geoms (density 5) that collide with the floor only, with a 1 cm margin. -->
    <geom contype="1" conaffinity="0" condim="3" friction="1 0.5 0.5" margin="0.01"
          density="5" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="150"/>
    <default class="leg">
      <geom type="capsule" size="0.08"/>
    </default>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 1.3" dir="0 0 -1" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1"
          rgba="0.8 0.9 0.8 1"/>

    <!-- Torso: a sphere on a free joint, 0.75 m above the floor. -->
    <body name="torso" pos="0 0 0.75">
      <camera name="track" mode="trackcom" pos="0 -3 0.3" xyaxes="1 0 0 0 0 1"/>
      <joint name="root" type="free" pos="0 0 0" limited="false" armature="0" damping="0"
             margin="0.01"/>
      <geom name="torso_geom" type="sphere" pos="0 0 0" size="0.25"/>

      <!-- Front left leg (+x, +y): fixed stub, hip link, ankle link. -->
      <body name="front_left_leg" pos="0 0 0">
        <geom name="aux_1_geom" class="leg" fromto="0 0 0 0.2 0.2 0"/>
        <body name="aux_1" pos="0.2 0.2 0">
          <joint name="hip_1" type="hinge" axis="0 0 1" pos="0 0 0" range="-30 30"/>
          <geom name="left_leg_geom" class="leg" fromto="0 0 0 0.2 0.2 0"/>
          <body pos="0.2 0.2 0">
            <joint name="ankle_1" type="hinge" axis="-1 1 0" pos="0 0 0" range="30 70"/>
            <geom name="left_ankle_geom" class="leg" fromto="0 0 0 0.4 0.4 0"/>
          </body>
        </body>
      </body>

      <!-- Front right leg (-x, +y). -->
      <body name="front_right_leg" pos="0 0 0">
        <geom name="aux_2_geom" class="leg" fromto="0 0 0 -0.2 0.2 0"/>
        <body name="aux_2" pos="-0.2 0.2 0">
          <joint name="hip_2" type="hinge" axis="0 0 1" pos="0 0 0" range="-30 30"/>
          <geom name="right_leg_geom" class="leg" fromto="0 0 0 -0.2 0.2 0"/>
          <body pos="-0.2 0.2 0">
            <joint name="ankle_2" type="hinge" axis="1 1 0" pos="0 0 0" range="-70 -30"/>
            <geom name="right_ankle_geom" class="leg" fromto="0 0 0 -0.4 0.4 0"/>
          </body>
        </body>
      </body>

      <!-- Back left leg (-x, -y). -->
      <body name="back_leg" pos="0 0 0">
        <geom name="aux_3_geom" class="leg" fromto="0 0 0 -0.2 -0.2 0"/>
        <body name="aux_3" pos="-0.2 -0.2 0">
          <joint name="hip_3" type="hinge" axis="0 0 1" pos="0 0 0" range="-30 30"/>
          <geom name="back_leg_geom" class="leg" fromto="0 0 0 -0.2 -0.2 0"/>
          <body pos="-0.2 -0.2 0">
            <joint name="ankle_3" type="hinge" axis="-1 1 0" pos="0 0 0" range="-70 -30"/>
            <geom name="third_ankle_geom" class="leg" fromto="0 0 0 -0.4 -0.4 0"/>
          </body>
        </body>
      </body>

      <!-- Back right leg (+x, -y). -->
      <body name="right_back_leg" pos="0 0 0">
        <geom name="aux_4_geom" class="leg" fromto="0 0 0 0.2 -0.2 0"/>
        <body name="aux_4" pos="0.2 -0.2 0">
          <joint name="hip_4" type="hinge" axis="0 0 1" pos="0 0 0" range="-30 30"/>
          <geom name="rightback_leg_geom" class="leg" fromto="0 0 0 0.2 -0.2 0"/>
          <body pos="0.2 -0.2 0">
            <joint name="ankle_4" type="hinge" axis="1 1 0" pos="0 0 0" range="30 70"/>
            <geom name="fourth_ankle_geom" class="leg" fromto="0 0 0 0.4 -0.4 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Action order (as in gym): leg 4, leg 1, leg 2, leg 3; hip then ankle for each. -->
  <actuator>
    <motor joint="hip_4"/>
    <motor joint="ankle_4"/>
    <motor joint="hip_1"/>
    <motor joint="ankle_1"/>
    <motor joint="hip_2"/>
    <motor joint="ankle_2"/>
    <motor joint="hip_3"/>
    <motor joint="ankle_3"/>
  </actuator>
</mujoco>
