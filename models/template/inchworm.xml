<!-- Inchworm robot template. Sizes here are placeholders: build.py sets every dimension,
     mass, stiffness and friction from the parameters (models/params.toml) and adds the
     elastic-body chain between the two feet. See models/README.md for provenance. -->
<mujoco model="inchworm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" gravity="0 0 -9.81"/>

  <default>
    <default class="silicone">
      <geom rgba="0.93 0.55 0.25 1" contype="0" conaffinity="0"/>
    </default>
    <default class="foot">
      <!-- normal contact only: the sole's tangential force is the bristle law, the foot body's "inchworm.sole"
           plugin (inchworm_mj/plugin/src/sole_plugin.c); priority makes condim 1 win -->
      <geom type="box" rgba="0.25 0.55 0.85 1" condim="1" priority="1"/>
    </default>
    <default class="block">
      <geom type="box" rgba="0.95 0.7 0.35 1" contype="0" conaffinity="0"/>
    </default>
    <default class="flex_hinge">
      <joint type="hinge" axis="0 1 0"/>
    </default>
  </default>

  <worldbody>
    <body name="rear_foot">
      <freejoint name="root"/>
      <geom name="rear_foot" class="foot" size="0.005 0.005 0.005"/>
      <site name="rear_sole" type="box" size="0.0055 0.0055 0.001" rgba="0 0 0 0"/>
      <site name="rear_anchor" size="0.0008" rgba="0.8 0.8 0.8 1"/>
    </body>
  </worldbody>

  <tendon>
    <!-- the NiTi spring between its two connectors; its force is the SMA actuator's -->
    <spatial name="sma_spring" width="0.0015" rgba="0.75 0.75 0.78 1">
      <site site="rear_anchor"/>
      <site site="front_anchor"/>
    </spatial>
  </tendon>

  <extension>
    <!-- the project's MuJoCo engine plugins (inchworm_mj/plugin/src/, loaded from the library that
         `inchworm-mj plugin-path` names): build.py configures the heater's "inchworm.sma" instance and adds an
         "inchworm.sole" instance on each foot body, from the parameters (every instance named, so MuJoCo's
         XML writer keeps their config) -->
    <plugin plugin="inchworm.sma">
      <instance name="spring"/>
    </plugin>
  </extension>

  <actuator>
    <!-- the heater: ctrl = heater current (A); the plugin's state = [temperature K, martensite fraction, the
         kinetics' heating and cooling fronts, the silicone sleeve's temperature K, the last step's current A],
         advanced every physics step; its force is the spring's tension on the tendon (with the
         spring's damping while taut). forcerange keeps the force a tension. -->
    <plugin name="heater" instance="spring" tendon="sma_spring" forcelimited="true" forcerange="-1000 0"
            ctrllimited="true" ctrlrange="0 10"/>
  </actuator>
</mujoco>
