<!-- A passive chain of five capsules on ball joints under gravity, contact disabled. Used by
     tests/scenarios/test_mjcf_mujoco.cc to compare fetalsim's reading and integration with
     MuJoCo's. The keyframe starts every joint turned and spinning. -->
<mujoco model="chain_ball">
  <compiler angle="degree" eulerseq="xyz"/>
  <option gravity="0 0 -9.81" timestep="1e-5" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <default>
    <geom density="1050" rgba="0.8 0.6 0.5 1"/>
  </default>
  <worldbody>
    <site name="anchor" pos="0 0 1"/>
    <body name="upper" pos="0 0 1" axisangle="1 0 0 20">
      <joint name="j_upper" type="ball"/>
      <geom name="g_upper" type="capsule" size="0.03 0.06" pos="0 0 -0.06"/>
      <body name="middle" pos="0 0 -0.12" quat="0.9659258 0 0.2588190 0">
        <joint name="j_middle" type="ball" pos="0 0 0.005"/>
        <geom type="capsule" size="0.025 0.055" pos="0 0 -0.055"/>
        <geom type="sphere" size="0.02" pos="0.02 0 -0.11"/>
        <body name="lower" pos="0.01 0 -0.11">
          <joint name="j_lower" type="ball"/>
          <inertial pos="0.002 -0.001 -0.05" mass="0.18" fullinertia="2.1e-4 2.0e-4 4.0e-5 1e-6 -2e-6 3e-6"/>
          <geom type="capsule" size="0.02 0.05" pos="0 0 -0.05"/>
          <body name="hand" pos="0 0 -0.1" euler="10 -5 30">
            <joint name="j_hand" type="ball"/>
            <geom type="capsule" size="0.018 0.04" pos="0 0 -0.04" quat="0.9990482 0.0436194 0 0"/>
            <body name="finger" pos="0 0 -0.08">
              <joint name="j_finger" type="ball"/>
              <geom type="capsule" size="0.012 0.025" pos="0 0 -0.025"/>
              <site name="tip" pos="0 0.004 -0.06"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="swing"
         qpos="0.95 0.20 0.10 0.2179449
               0.9 -0.3 0.2 0.2449490
               0.98 0.1 -0.15 0.0866025
               0.93 0.0 0.3 -0.2104757
               0.97 0.1 0.1 0.1886796"
         qvel="1.0 -0.5 0.8  -2.0 0.5 1.5  0.5 2.0 -1.0  3.0 0.0 -1.0  -1.5 2.5 0.5"/>
    <key name="rest"/>
  </keyframe>
</mujoco>
