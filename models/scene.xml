<!-- Scene for the inchworm robot: floor (the test surface), lights, cameras, a millimetre ruler.
     build.py loads this file, which includes the robot, and fills in parameters. -->
<mujoco model="inchworm scene">
  <include file="inchworm.xml"/>

  <visual>
    <global offwidth="1920" offheight="1080"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="surface" type="2d" builtin="checker" rgb1="0.62 0.48 0.32" rgb2="0.58 0.45 0.30" width="64" height="64"/>
    <material name="surface" texture="surface" texrepeat="40 40"/>
    <material name="ruler" rgba="0.95 0.95 0.9 1"/>
    <material name="tick" rgba="0.05 0.05 0.05 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.03 -0.15 0.25" dir="0 0.5 -1" diffuse="0.6 0.6 0.6" castshadow="true"/>
    <!-- floor: the test surface; its friction is carried by the feet (priority geoms), see friction.py -->
    <geom name="floor" type="plane" size="0.5 0.5 0.01" material="surface" condim="3"/>
    <!-- ruler beside the robot (no collisions); ticks every 10 mm are added by build.py -->
    <body name="ruler" pos="0.05 0.012 0">
      <geom name="ruler" type="box" size="0.1 0.003 0.0002" pos="0 0 0.0002" material="ruler" contype="0" conaffinity="0"/>
    </body>
    <camera name="side" pos="0.04 -0.22 0.03" xyaxes="1 0 0 0 0.15 1" fovy="30"/>
    <camera name="top" pos="0.04 0 0.25" xyaxes="1 0 0 0 1 0" fovy="30"/>
    <camera name="track" mode="trackcom" pos="0.0 -0.18 0.06" xyaxes="1 0 0 0 0.35 1" fovy="30"/>
  </worldbody>
</mujoco>
