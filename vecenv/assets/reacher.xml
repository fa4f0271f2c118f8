<!--
  Reacher: a two-link planar arm that moves its fingertip to a target.

  Written for this project. It reproduces the physics of gym's reacher.xml
  (openai/gym, gym/envs/mujoco/assets/reacher.xml, MIT), and
  tests/vecenv/model_files_test.cc checks that both compile under MuJoCo 2.2.2 to the same
  model. Angles are in radians. No geom has contype 1, so nothing collides. The target is a
  body on two slide joints that the task code places at reset. Visual extras are left out.
-->
<mujoco model="reacher">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>

  <default>
    <joint limited="true" armature="1" damping="1"/>
    <geom contype="0" conaffinity="1" condim="3" friction="1 0.1 0.1" density="1000"
          rgba="0.7 0.7 0 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="200"/>
  </default>

  <worldbody>
    <!-- Arena: ground plane and four low walls. -->
    <geom name="ground" type="plane" pos="0 0 0" size="1 1 10" conaffinity="0"
          rgba="0.9 0.9 0.9 1"/>
    <geom name="sideS" type="capsule" fromto="-0.3 -0.3 0.01 0.3 -0.3 0.01" size="0.02"
          conaffinity="0" rgba="0.9 0.4 0.6 1"/>
    <geom name="sideE" type="capsule" fromto="0.3 -0.3 0.01 0.3 0.3 0.01" size="0.02"
          conaffinity="0" rgba="0.9 0.4 0.6 1"/>
    <geom name="sideN" type="capsule" fromto="-0.3 0.3 0.01 0.3 0.3 0.01" size="0.02"
          conaffinity="0" rgba="0.9 0.4 0.6 1"/>
    <geom name="sideW" type="capsule" fromto="-0.3 -0.3 0.01 -0.3 0.3 0.01" size="0.02"
          conaffinity="0" rgba="0.9 0.4 0.6 1"/>

    <!-- Arm: a fixed base post, then two links turning about z. -->
    <geom name="root" type="cylinder" fromto="0 0 0 0 0 0.02" size="0.011" conaffinity="0"
          rgba="0.9 0.4 0.6 1"/>
    <body name="body0" pos="0 0 0.01">
      <joint name="joint0" type="hinge" axis="0 0 1" pos="0 0 0" limited="false"/>
      <geom name="link0" type="capsule" fromto="0 0 0 0.1 0 0" size="0.01" rgba="0 0.4 0.6 1"/>
      <body name="body1" pos="0.1 0 0">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0" range="-3 3"/>
        <geom name="link1" type="capsule" fromto="0 0 0 0.1 0 0" size="0.01" rgba="0 0.4 0.6 1"/>
        <!-- Fingertip: a small sphere just past the end of the second link. -->
        <body name="fingertip" pos="0.11 0 0">
          <geom name="fingertip" type="sphere" pos="0 0 0" size="0.01" rgba="0 0.8 0.6 1"/>
        </body>
      </body>
    </body>

    <!-- Target: a sphere on x/y slides, limited to the arena. -->
    <body name="target" pos="0.1 -0.1 0.01">
      <joint name="target_x" type="slide" axis="1 0 0" pos="0 0 0" range="-0.27 0.27" ref="0.1"
             armature="0" damping="0" stiffness="0"/>
      <joint name="target_y" type="slide" axis="0 1 0" pos="0 0 0" range="-0.27 0.27" ref="-0.1"
             armature="0" damping="0" stiffness="0"/>
      <geom name="target" type="sphere" pos="0 0 0" size="0.009" conaffinity="0"
            rgba="0.9 0.2 0.2 1"/>
    </body>
  </worldbody>

  <actuator>
    <motor joint="joint0"/>
    <motor joint="joint1"/>
  </actuator>
</mujoco>
