<!-- The passive chain of models/validation/chain_free.toml written as MuJoCo MJCF: five
     uniform solid cylinders (length 0.1 m, radius 0.01 m, mass 0.1 kg, the inertia given) on
     ball joints along -z under gravity, with the same initial rotations and spins (the key's
     qpos are the files' axis-angle rotations as quaternions; its qvel are the angular velocities
     in each child's frame, MuJoCo's convention, R_FM^T times the model file's speeds). An end
     site at the last segment's lower end. scenarios/example_mjcf_chain.toml runs it. -->
<mujoco model="chain_mjcf">
  <compiler angle="degree"/>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="seg0" pos="0 0 0">
      <joint name="j0" type="ball"/>
      <inertial pos="0 0 -0.05" mass="0.1" diaginertia="8.583333333333336e-5 8.583333333333336e-5 5.0e-6"/>
      <geom type="cylinder" size="0.01 0.05" pos="0 0 -0.05" mass="0.1"/>
      <body name="seg1" pos="0 0 -0.1">
        <joint name="j1" type="ball"/>
        <inertial pos="0 0 -0.05" mass="0.1" diaginertia="8.583333333333336e-5 8.583333333333336e-5 5.0e-6"/>
        <geom type="cylinder" size="0.01 0.05" pos="0 0 -0.05" mass="0.1"/>
        <body name="seg2" pos="0 0 -0.1">
          <joint name="j2" type="ball"/>
          <inertial pos="0 0 -0.05" mass="0.1" diaginertia="8.583333333333336e-5 8.583333333333336e-5 5.0e-6"/>
          <geom type="cylinder" size="0.01 0.05" pos="0 0 -0.05" mass="0.1"/>
          <body name="seg3" pos="0 0 -0.1">
            <joint name="j3" type="ball"/>
            <inertial pos="0 0 -0.05" mass="0.1" diaginertia="8.583333333333336e-5 8.583333333333336e-5 5.0e-6"/>
            <geom type="cylinder" size="0.01 0.05" pos="0 0 -0.05" mass="0.1"/>
            <body name="seg4" pos="0 0 -0.1">
              <joint name="j4" type="ball"/>
              <inertial pos="0 0 -0.05" mass="0.1" diaginertia="8.583333333333336e-5 8.583333333333336e-5 5.0e-6"/>
              <geom type="cylinder" size="0.01 0.05" pos="0 0 -0.05" mass="0.1"/>
              <site name="end" pos="0 0 -0.1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="start"
         qpos="0.984807753012208 0.1503837156513181 0.08682411919477966 0.0 0.9537169507482269 -0.10284736593894105 0.2825710480125762 0.0 0.9914448613738104 -0.12265451145110631 -0.0446425545433534 0.0 0.9396926207859084 0.11697769347013959 -0.3213938357699429 0.0 0.9762960071199334 0.15304591873303092 0.15304591873303092 0.0"
         qvel="0.8584212165660148 -0.00836846815316572 2.074377734090417 -1.7687971957626958 0.3021659021672427 0.007228266007856754 0.6206437911183327 2.1180295713485777 -0.662383589349271 0.19181390709486548 -1.5209945242706013 0.9379675272544619 1.9527861851478228 -0.1527861851478226 -0.850460167629142"/>
  </keyframe>
</mujoco>
