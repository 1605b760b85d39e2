<!-- Universal joints written as MuJoCo writes them, two perpendicular hinges through one point
     in one body (axes off the frame axes, refs, a range that is not reached, a spring):
     compared with MuJoCo by tests/scenarios/test_mjcf_mujoco.cc. -->
<mujoco model="chain_universal">
  <compiler angle="degree" autolimits="true"/>
  <option gravity="0 0 -9.81" timestep="1e-5" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="upper" pos="0 0 1" euler="10 0 20">
      <joint name="u1" axis="1 0 0" pos="0 0 0.01" ref="5"/>
      <joint name="u2" axis="0 1 0" pos="0 0 0.01" ref="-10" range="-170 170"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.03"/>
      <body name="lower" pos="0 0 -0.2" axisangle="0 0 1 30">
        <joint name="w1" axis="0.6 0.8 0" stiffness="0.5" springref="20"/>
        <joint name="w2" axis="0 0 1" ref="15"/>
        <geom type="box" size="0.02 0.04 0.08" pos="0 0.01 -0.08" euler="0 10 0"/>
        <site name="tip" pos="0.01 0.02 -0.16"/>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="start" qpos="0.4 -0.5 0.8 1.0" qvel="2.0 -1.5 3.0 -4.0"/>
  </keyframe>
</mujoco>
