<mujoco model="m">
  <compiler angle="degree" meshdir="meshes" inertiafromgeom="auto" eulerseq="xyz"/>
  <asset><mesh name="o" file="octahedron.obj" scale="1e-320 1 1"/><mesh file="open_triangle.obj"/></asset>
  <default><geom size="0.1"/><joint limited="true" range="-1e308 1e308"/></default>
  <worldbody>
    <body name="b" pos="0 0 1" quat="0 0 0 0" euler="1e308 0 0">
      <joint type="hinge" axis="0 0 1e-320" stiffness="1e308"/>
      <joint type="hinge" axis="1 0 0"/>
      <geom type="mesh" mesh="o" density="1e308"/>
      <geom type="capsule" fromto="0 0 0 0 0 0" size="1e-320"/>
      <inertial pos="0 0 0" mass="1e-320" fullinertia="1 1 1 0 0 0"/>
      <body name="c"><joint type="ball"/><geom type="box" size="1 1 1e308"/></body>
    </body>
  </worldbody>
  <keyframe><key qpos="nan 1 2 3 4 5 6"/></keyframe>
</mujoco>
