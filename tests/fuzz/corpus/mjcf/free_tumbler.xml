<!-- A free body tumbling under gravity with a hinged and a ball-jointed child: the free joint's
     qpos (position, quaternion) and qvel (linear velocity in ground, angular velocity in the
     body) against MuJoCo, tests/scenarios/test_mjcf_mujoco.cc. -->
<mujoco model="free_tumbler">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81" timestep="1e-5" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="trunk" pos="0.1 -0.2 1.5" euler="0.3 -0.2 0.5">
      <freejoint name="root"/>
      <geom type="box" size="0.08 0.05 0.12"/>
      <geom type="sphere" size="0.06" pos="0 0 0.16" density="800"/>
      <body name="arm" pos="0.1 0 0.08" axisangle="0 1 0 0.4">
        <joint name="shoulder" axis="0 1 0.3" pos="0 0 0.01"/>
        <geom type="capsule" fromto="0 0 0 0.15 0 0" size="0.02"/>
        <site name="hand" pos="0.17 0 0"/>
      </body>
      <body name="leg" pos="0 0 -0.12">
        <joint name="hip" type="ball"/>
        <geom type="capsule" fromto="0 0 0 0 0.02 -0.2" size="0.03"/>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="throw" qpos="0.1 -0.2 1.5  0.9 0.1 -0.2 0.3  0.5  0.95 0.2 -0.1 0.2"
         qvel="0.5 -0.3 2.0  1.0 -2.0 3.0  -4.0  2.0 1.0 -1.5"/>
  </keyframe>
</mujoco>
