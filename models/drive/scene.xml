<!--
  The drive of drive.xml on a steel mounting plate, with lights and three named
  cameras: "top" (plan view of the whole drive), "perspective" (three-quarter view) and
  "closeup" (the heads over the platters, where track error shows).
-->
<mujoco model="drive scene">
  <include file="drive.xml"/>

  <statistic center="0 0 0.01" extent="0.3" meansize="0.01"/>

  <visual>
    <headlight diffuse="0.3 0.3 0.3" ambient="0.15 0.15 0.15" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="135" elevation="-30" offwidth="1280" offheight="720"/>
    <map znear="0.01" zfar="50"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="256" height="1536"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="200" height="200"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="20 20"
              reflectance="0.1"/>
    <material name="plate" rgba="0.45 0.47 0.50 1" specular="0.4" shininess="0.3"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.3 -0.4 0.8" dir="-0.3 0.4 -0.8" type="directional" diffuse="0.45 0.45 0.45"/>
    <light name="fill" pos="-0.4 0.3 0.6" dir="0.4 -0.3 -0.6" type="directional" diffuse="0.2 0.2 0.2"/>
    <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 -0.03" material="groundplane"
          contype="0" conaffinity="0"/>
    <!-- The plate the frame is bolted to (rigid frame) or that stands in for a shaker table. -->
    <geom name="plate" type="box" size="0.15 0.17 0.005" pos="0 0 -0.025" material="plate"
          contype="0" conaffinity="0" group="2"/>
    <camera name="top" pos="0 0 0.55" xyaxes="1 0 0 0 1 0" fovy="35"/>
    <camera name="perspective" pos="0.19 -0.24 0.23" xyaxes="0.7776 0.6287 0 -0.3808 0.471 0.7957"
            fovy="40"/>
    <camera name="closeup" pos="0.14 -0.05 0.12" xyaxes="0.6247 0.7809 0 -0.4951 0.3961 0.7733"
            fovy="30"/>
  </worldbody>
</mujoco>
