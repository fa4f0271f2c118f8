<!--
  InvertedPendulum: a pole hinged on a cart that slides along a rail; the cart is pushed to
  keep the pole upright.

  Written for this project. It reproduces the physics of gym's inverted_pendulum.xml
  (openai/gym, gym/envs/mujoco/assets/inverted_pendulum.xml, MIT), and
  tests/vecenv/model_files_test.cc checks that both compile under MuJoCo 2.2.2 to the same
  model. No geom has contype 1, so nothing collides. Note the pole is not quite vertical: its
  top is offset 1 mm in x, as in gym.
-->
<mujoco model="inverted pendulum">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81"/>
  <size nstack="3000"/>

  <default>
    <joint limited="true" armature="0" damping="1"/>
    <geom contype="0" conaffinity="1" condim="3" friction="1 0.1 0.1" density="1000"
          rgba="0.7 0.7 0 1"/>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 3" dir="0 0 -1"/>
    <!-- Rail: a capsule along x, half-length 1 m. -->
    <geom name="rail" type="capsule" pos="0 0 0" zaxis="1 0 0" size="0.02 1"
          rgba="0.3 0.3 0.7 1"/>

    <!-- Cart on the rail. -->
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" pos="0 0 0" range="-1 1"/>
      <geom name="cart" type="capsule" pos="0 0 0" zaxis="1 0 0" size="0.1 0.1"/>

      <!-- Pole, hinged at the cart centre, 0.6 m long. -->
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0" pos="0 0 0" range="-90 90"/>
        <geom name="cpole" type="capsule" fromto="0 0 0 0.001 0 0.6" size="0.049"
              rgba="0 0.7 0.7 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="slide" joint="slider" gear="100" ctrllimited="true" ctrlrange="-3 3"/>
  </actuator>
</mujoco>
