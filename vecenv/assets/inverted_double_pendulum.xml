<!--
  InvertedDoublePendulum: two poles in a chain, hinged on a cart that slides along a rail; the
  cart is pushed to keep the tip of the upper pole high.

  Written for this project. It reproduces the physics of gym's inverted_double_pendulum.xml
  (openai/gym, gym/envs/mujoco/assets/inverted_double_pendulum.xml, MIT), and
  tests/vecenv/model_files_test.cc checks that both compile under MuJoCo 2.2.2 to the same
  model. No geom has contype 1, so nothing collides. Gravity has a tiny x component (1e-5),
  as in gym. Gym's custom "frame_skip" numeric (2, unused: the env steps 5 frames) is left
  out.

  qpos/qvel order: slider, hinge, hinge2.
-->
<mujoco model="cartpole">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4" gravity="1e-5 0 -9.81"/>
  <size nstack="3000"/>

  <default>
    <joint armature="0" damping="0.05"/>
    <geom contype="0" conaffinity="1" condim="3" friction="1 0.1 0.1" density="1000"
          rgba="0.7 0.7 0 1"/>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" pos="0 0 -3" size="40 40 40" rgba="0.8 0.9 0.8 1"/>
    <!-- Rail: a capsule along x, half-length 1 m. -->
    <geom name="rail" type="capsule" pos="0 0 0" zaxis="1 0 0" size="0.02 1"
          rgba="0.3 0.3 0.7 1"/>

    <!-- Cart on the rail; the limit activates 1 cm before the range ends. -->
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" pos="0 0 0" limited="true" range="-1 1"
             margin="0.01"/>
      <geom name="cart" type="capsule" pos="0 0 0" zaxis="1 0 0" size="0.1 0.1"/>

      <!-- Lower pole, hinged at the cart centre (no limit). -->
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0" pos="0 0 0" limited="false"/>
        <geom name="cpole" type="capsule" fromto="0 0 0 0 0 0.6" size="0.045"
              rgba="0 0.7 0.7 1"/>

        <!-- Upper pole, hinged at the top of the lower one; its tip is marked by a site. -->
        <body name="pole2" pos="0 0 0.6">
          <joint name="hinge2" type="hinge" axis="0 1 0" pos="0 0 0" limited="false"/>
          <geom name="cpole2" type="capsule" fromto="0 0 0 0 0 0.6" size="0.045"
                rgba="0 0.7 0.7 1"/>
          <site name="tip" pos="0 0 0.6" size="0.01 0.01 0.005"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="slide" joint="slider" gear="500" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
