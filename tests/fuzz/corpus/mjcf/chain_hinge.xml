<!-- Hinges with axes off z, a hinge ref, a hinge spring, euler frames in degrees (moving and
     fixed axes), fromto capsules and a welded body: compared with MuJoCo by
     tests/scenarios/test_mjcf_mujoco.cc. -->
<mujoco model="chain_hinge">
  <compiler angle="degree" eulerseq="zyx"/>
  <option gravity="0 0 -9.81" timestep="1e-5" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <default>
    <joint type="hinge" axis="0 1 0"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.5" euler="30 10 -20">
      <joint name="h_base" axis="1 0.2 0" ref="15"/>
      <geom type="capsule" fromto="0 0 0  0.02 0 -0.15" size="0.03"/>
      <body name="arm" pos="0.02 0 -0.15" euler="0 45 0">
        <joint name="h_arm" axis="0.3 0.5 0.8" pos="0 0 0.01" stiffness="0.8" springref="10"/>
        <geom type="capsule" fromto="0 0 0  0 0.01 -0.12" size="0.025" density="900"/>
        <geom type="box" size="0.01 0.02 0.015" pos="0 0.01 -0.06" euler="5 10 15"/>
        <body name="cuff" pos="0 0.01 -0.12" xyaxes="0 1 0 -1 0 0">
          <geom type="cylinder" fromto="0 0 0 0 0 -0.02" size="0.02" mass="0.05"/>
          <body name="hand" pos="0 0 -0.02" zaxis="0.2 0 -1">
            <joint name="h_hand" axis="0 0 1" ref="-30"/>
            <geom type="ellipsoid" size="0.02 0.03 0.05" pos="0 0 -0.05"/>
            <site name="tip" pos="0.01 0 -0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="start" qpos="0.6 -0.4 1.2" qvel="2.0 -3.0 5.0"/>
  </keyframe>
</mujoco>
