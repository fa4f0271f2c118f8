<!--
  Swimmer: a three-link planar snake moving through a viscous fluid.

  Written for this project. It reproduces the physics of gym's swimmer.xml
  (openai/gym, gym/envs/mujoco/assets/swimmer.xml, MIT), and
  tests/vecenv/model_files_test.cc checks that both compile under MuJoCo 2.2.2 to the same
  model. Propulsion comes from the medium (density 4000, viscosity 0.1); collision="predefined"
  with no predefined pairs turns contacts off entirely. Visual extras are left out.
-->
<mujoco model="swimmer">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4" collision="predefined" density="4000"
          viscosity="0.1"/>

  <default>
    <joint armature="0.1"/>
    <geom contype="1" conaffinity="1" condim="1" density="1000" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="150"/>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 1.3" dir="0 0 -1" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="40 40 0.1" condim="3"
          rgba="0.8 0.9 0.8 1"/>

    <!-- Front link (torso), free to slide in the plane and turn about z. -->
    <body name="torso" pos="0 0 0">
      <camera name="track" mode="trackcom" pos="0 -3 3" xyaxes="1 0 0 0 1 1"/>
      <joint name="slider1" type="slide" axis="1 0 0" pos="0 0 0" limited="false"/>
      <joint name="slider2" type="slide" axis="0 1 0" pos="0 0 0" limited="false"/>
      <joint name="free_body_rot" type="hinge" axis="0 0 1" pos="0 0 0" limited="false"/>
      <geom type="capsule" fromto="1.5 0 0 0.5 0 0" size="0.1"/>

      <!-- Middle link, hinged at the back end of the torso. -->
      <body name="mid" pos="0.5 0 0">
        <joint name="motor1_rot" type="hinge" axis="0 0 1" pos="0 0 0" limited="true"
               range="-100 100"/>
        <geom type="capsule" fromto="0 0 0 -1 0 0" size="0.1"/>

        <!-- Back link, hinged at the back end of the middle link. -->
        <body name="back" pos="-1 0 0">
          <joint name="motor2_rot" type="hinge" axis="0 0 1" pos="0 0 0" limited="true"
                 range="-100 100"/>
          <geom type="capsule" fromto="0 0 0 -1 0 0" size="0.1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor joint="motor1_rot"/>
    <motor joint="motor2_rot"/>
  </actuator>
</mujoco>
