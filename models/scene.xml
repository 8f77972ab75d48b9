<!-- inchworm_mj robot on sandpaper, written by `inchworm-mj export-model`: load the project's plugin library first (`inchworm-mj plugin-path`; models/README.md); the heater runs 4 A for 60 s of every 240 s from t = 1 s -->
<mujoco model="inchworm scene">
  <compiler angle="radian"/>

  <option integrator="implicitfast" cone="elliptic"/>

  <visual>
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.3 0.3 0.3" specular="0.15 0.15 0.15"/>
  </visual>

  <default>
    <default class="silicone">
      <geom contype="0" conaffinity="0" rgba="0.93 0.55 0.25 1"/>
    </default>
    <default class="foot">
      <geom type="box" condim="1" priority="1" rgba="0.25 0.55 0.85 1"/>
    </default>
    <default class="block">
      <geom type="box" contype="0" conaffinity="0" rgba="0.95 0.7 0.35 1"/>
    </default>
    <default class="flex_hinge">
      <joint axis="0 1 0"/>
    </default>
    <default class="ruler_tick">
      <site size="0.0002 0.004 5e-05" type="box" group="4" rgba="0.05 0.05 0.05 1"/>
    </default>
  </default>

  <extension>
    <plugin plugin="inchworm.sma">
      <instance name="spring">
        <config key="heat_capacity_j_k" value="1.9980952424977898"/>
        <config key="latent_j" value="57.77049566122642"/>
        <config key="conductance_w_k" value="0.0399718978244119"/>
        <config key="surface_m2" value="0.0014804406601634037"/>
        <config key="emissivity" value="0.4"/>
        <config key="ambient_k" value="298.15"/>
        <config key="resistance_martensite_ohm" value="0.4799999999999999"/>
        <config key="resistance_austenite_ohm" value="0.6"/>
        <config key="phase_change" value="1.0"/>
        <config key="kinetics" value="tanaka"/>
        <config key="austenite_start_k" value="341.15"/>
        <config key="austenite_finish_k" value="351.15"/>
        <config key="martensite_start_k" value="325.15"/>
        <config key="martensite_finish_k" value="315.15"/>
        <config key="stress_coeff_austenite_pa_k" value="8000000.0"/>
        <config key="stress_coeff_martensite_pa_k" value="7100000.0"/>
        <config key="stress_per_force_pa_n" value="28900660.698010337"/>
        <config key="embedded" value="external"/>
        <config key="sleeve_heat_capacity_j_k" value="0.0"/>
        <config key="sleeve_wire_conductance_w_k" value="0.0"/>
        <config key="sleeve_air_conductance_w_k" value="0.0"/>
        <config key="sleeve_surface_m2" value="0.0"/>
        <config key="sleeve_emissivity" value="0.0"/>
        <config key="force_law" value="spring"/>
        <config key="rate_martensite_n_m" value="400.0"/>
        <config key="rate_austenite_n_m" value="933.3333333333334"/>
        <config key="austenite_length_m" value="0.03"/>
        <config key="martensite_set_m" value="0.02"/>
        <config key="paper_a1" value="0.0"/>
        <config key="paper_a2" value="0.0"/>
        <config key="paper_a3" value="0.0"/>
        <config key="paper_b1" value="0.0"/>
        <config key="paper_b2" value="0.0"/>
        <config key="paper_b3" value="0.0"/>
        <config key="wire_area_m2" value="7.853981633974483e-07"/>
        <config key="reference_length_m" value="0.05"/>
        <config key="damping_n_s_m" value="0.5"/>
        <config key="initial_martensite" value="0.99"/>
        <config key="drive_current_a" value="4.0"/>
        <config key="drive_period_s" value="240.0"/>
        <config key="drive_on_s" value="60.0"/>
        <config key="drive_start_s" value="1.0"/>
      </instance>
    </plugin>
    <plugin plugin="inchworm.sole">
      <instance name="rear_bristles">
        <config key="geom" value="rear_foot"/>
        <config key="site" value="rear_sole"/>
        <config key="floor" value="floor"/>
        <config key="rows_x_m" value="-0.004166666666666667 -0.0025 -0.0008333333333333332 0.0008333333333333337 0.0025 0.004166666666666667"/>
        <config key="k_n_m" value="1.884955592153876 1.884955592153876 1.884955592153876 1.884955592153876 1.884955592153876"/>
        <config key="w" value="0.152 0.176 0.2 0.22399999999999998 0.248"/>
        <config key="static" value="0.625 0.6701219512195122 0.6475609756097561"/>
        <config key="kinetic" value="0.5 0.5360975609756098 0.5180487804878049"/>
        <config key="length_m" value="0.0015"/>
        <config key="damping_time_s" value="0.01"/>
        <config key="rate" value="0.02388619650467885"/>
        <config key="ref_speed_m_s" value="0.001"/>
        <config key="dwell" value="0.0"/>
        <config key="heal_s" value="0.14"/>
        <config key="memory_m" value="0.00014"/>
        <config key="held_slip_m_s" value="1e-06"/>
        <config key="settled_age_s" value="3600.0"/>
      </instance>
      <instance name="front_bristles">
        <config key="geom" value="front_foot"/>
        <config key="site" value="front_sole"/>
        <config key="floor" value="floor"/>
        <config key="rows_x_m" value="-0.004166666666666667 -0.0025 -0.0008333333333333332 0.0008333333333333337 0.0025 0.004166666666666667"/>
        <config key="k_n_m" value="1.884955592153876 1.884955592153876 1.884955592153876 1.884955592153876 1.884955592153876"/>
        <config key="w" value="0.152 0.176 0.2 0.22399999999999998 0.248"/>
        <config key="static" value="0.625 0.6701219512195122 0.6475609756097561"/>
        <config key="kinetic" value="0.5 0.5360975609756098 0.5180487804878049"/>
        <config key="length_m" value="0.0015"/>
        <config key="damping_time_s" value="0.01"/>
        <config key="rate" value="0.02388619650467885"/>
        <config key="ref_speed_m_s" value="0.001"/>
        <config key="dwell" value="0.0"/>
        <config key="heal_s" value="0.14"/>
        <config key="memory_m" value="0.00014"/>
        <config key="held_slip_m_s" value="1e-06"/>
        <config key="settled_age_s" value="3600.0"/>
      </instance>
    </plugin>
  </extension>

  <asset>
    <texture type="2d" colorspace="auto" name="surface" builtin="checker" rgb1="0.45 0.4 0.33" rgb2="0.414 0.368 0.3036" width="64" height="64"/>
    <texture type="2d" colorspace="auto" name="mm_grid" builtin="flat" mark="edge" rgb1="0.97 0.97 0.94" markrgb="0.45 0.45 0.45" width="16" height="16"/>
    <material name="surface" texture="surface" texrepeat="40 40" specular="0.1" rgba="0.45 0.4 0.33 1"/>
    <material name="ruler" texture="mm_grid" texrepeat="1000 1000" texuniform="true"/>
  </asset>

  <worldbody>
    <geom name="floor" size="0.5 0.5 0.01" type="plane" solref="0.004" material="surface"/>
    <camera name="side" quat="0.843519 0.537099 0 0" pos="0.05 -0.1233 0.0675" fovy="30"/>
    <camera name="top" pos="0.05 -0.004 0.14" fovy="30"/>
    <camera name="track" quat="0.843519 0.537099 0 0" pos="0.03 -0.0997 0.0505" mode="trackcom" fovy="30"/>
    <light name="key" pos="0.05 -0.15 0.25" dir="0 0.447214 -0.894427" diffuse="0.5 0.5 0.5"/>
    <body name="rear_foot" pos="0.005 0 0.005">
      <joint name="root" type="free"/>
      <geom name="rear_foot" class="foot" size="0.005 0.005 0.005" solref="0.004" density="1070"/>
      <geom name="strip_0" class="silicone" size="0.0075 0.005 0.0025" pos="0.0025 0 0.0075" type="box" density="1070"/>
      <geom size="0.0006" pos="0.005625 0 -0.001" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00119361"/>
      <site name="rear_sole" size="0.0055 0.0055 0.001" pos="0 0 -0.005" type="box" rgba="0 0 0 0"/>
      <site name="rear_anchor" size="0.0008" pos="0.005625 0 -0.001" rgba="0.8 0.8 0.8 1"/>
      <plugin instance="rear_bristles"/>
      <body name="segment_1" pos="0.01 0 0.0075">
        <joint name="hinge_1" class="flex_hinge" stiffness="0.00216992" damping="2.16992e-05"/>
        <geom name="strip_1" class="silicone" size="0.005 0.005 0.0025" pos="0.005 0 0" type="box" density="1070"/>
        <geom name="block_0_1" class="block" size="0.0015 0.005 0.003" pos="0.005 0 0.0055" density="1070"/>
        <body name="segment_2" pos="0.01 0 0">
          <joint name="hinge_2" class="flex_hinge" stiffness="0.00257493" damping="2.57493e-05"/>
          <geom name="strip_2" class="silicone" size="0.005 0.005 0.0025" pos="0.005 0 0" type="box" density="1070"/>
          <geom name="block_1_2" class="block" size="0.0015 0.005 0.003" pos="0.005 0 0.0055" density="1070"/>
          <body name="segment_3" pos="0.01 0 0">
            <joint name="hinge_3" class="flex_hinge" stiffness="0.00257493" damping="2.57493e-05"/>
            <geom name="strip_3" class="silicone" size="0.005 0.005 0.0025" pos="0.005 0 0" type="box" density="1070"/>
            <geom name="block_2_3" class="block" size="0.0015 0.005 0.003" pos="0.005 0 0.0055" density="1070"/>
            <body name="segment_4" pos="0.01 0 0">
              <joint name="hinge_4" class="flex_hinge" stiffness="0.00216992" damping="2.16992e-05"/>
              <geom name="strip_4" class="silicone" size="0.0075 0.005 0.0025" pos="0.0075 0 0" type="box" density="1070"/>
              <body name="front_foot" pos="0.01 0 -0.0075">
                <geom name="front_foot" class="foot" size="0.005 0.005 0.005" solref="0.004" density="1070"/>
                <geom size="0.0006" pos="-0.005625 0 -0.001" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00119361"/>
                <site name="front_sole" size="0.0055 0.0055 0.001" pos="0 0 -0.005" type="box" rgba="0 0 0 0"/>
                <site name="front_anchor" size="0.0008" pos="-0.005625 0 -0.001"/>
                <plugin instance="front_bristles"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="ruler" childclass="ruler_tick" pos="0 -0.01 0">
      <geom name="ruler" size="0.1075 0.004 0.0002" pos="0.0975 0 0.0002" type="box" contype="0" conaffinity="0" material="ruler"/>
      <site name="mm" size="0.0001 0.004 5e-05" pos="-0.0085 0 0.0004" rgba="0.97 0.97 0.94 1"/>
      <site name="0" pos="0 0 0.0004"/>
      <site name="10" pos="0.01 0 0.0004"/>
      <site name="20" pos="0.02 0 0.0004"/>
      <site name="30" pos="0.03 0 0.0004"/>
      <site name="40" pos="0.04 0 0.0004"/>
      <site name="50" pos="0.05 0 0.0004"/>
      <site name="60" pos="0.06 0 0.0004"/>
      <site name="70" pos="0.07 0 0.0004"/>
      <site name="80" pos="0.08 0 0.0004"/>
      <site name="90" pos="0.09 0 0.0004"/>
      <site name="100" pos="0.1 0 0.0004"/>
      <site name="110" pos="0.11 0 0.0004"/>
      <site name="120" pos="0.12 0 0.0004"/>
      <site name="130" pos="0.13 0 0.0004"/>
      <site name="140" pos="0.14 0 0.0004"/>
      <site name="150" pos="0.15 0 0.0004"/>
      <site name="160" pos="0.16 0 0.0004"/>
      <site name="170" pos="0.17 0 0.0004"/>
      <site name="180" pos="0.18 0 0.0004"/>
      <site name="190" pos="0.19 0 0.0004"/>
      <site name="200" pos="0.2 0 0.0004"/>
    </body>
  </worldbody>

  <tendon>
    <spatial name="sma_spring" limited="true" range="0.03 1" solreflimit="0.004" width="0.0015" rgba="0.75 0.75 0.78 1" springlength="0.03875">
      <site site="rear_anchor"/>
      <site site="front_anchor"/>
    </spatial>
  </tendon>

  <actuator>
    <plugin name="heater" tendon="sma_spring" ctrlrange="0 10" ctrllimited="true" forcelimited="true" forcerange="-1000 0" instance="spring"/>
  </actuator>
</mujoco>
