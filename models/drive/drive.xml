<!--
  5.25-inch disk drive: head/disk assembly (HDA) on four shock mounts in a supporting
  frame, with a balanced rotary actuator driven by a voice-coil motor (VCM).

  Planar 3-DOF mount model of D. B. Davies (MIT, 1991); see README.md for the
  derivation of every number. The numbers below are the thesis drive's defaults:
  adcs_mj.physics.model.build_model overwrites every physics number from the
  DriveConfig, so edit the TOML, not this file, to change the simulated drive.

  Coordinates: origin at the mount centre (the elastic centre of the four mounts) at
  equilibrium, x across the drive, y along it, z up out of the disk plane. Lengths in
  metres, masses in kilograms, angles in radians.

  As written, the frame is "mounted" (free to slide and turn in the plane, pushed by the
  motors frame_fx, frame_fy, frame_tz). build_model(frame="rigid") deletes those three
  joints and motors, which welds the frame to the world.
-->
<mujoco model="drive">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>

  <!-- h = 10 us (cfg.simulation.timestep_s): 5 steps per 50 us servo sample.
       RK4 (cfg.simulation.integrator): a first-order integrator would shift the phase of
       the mount modes by about w h / 2, as large as the ADCS residual under study.
       Gravity acts along z, normal to the disk plane: it does no work on any DOF
       (slides x, y and hinges about z), so it leaves the in-plane dynamics untouched;
       the accelerometers read it only on their z axes, which are never used.
       No contacts: the mechanism has none, and switching collision off skips the
       broad phase every step. -->
  <option timestep="1e-05" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <default>
    <default class="drive">
      <joint limited="false" armature="0" frictionloss="0"/>
      <site group="4" size="0.002" rgba="1 0.4 0 1"/>
      <!-- Shock-mount joints: the HDA relative to the frame. Stiffness and damping are
           the diagonal of K and B minus the part carried by the tendon mount_xy. -->
      <default class="mount">
        <joint type="slide" stiffness="116695.2416 0 0" damping="215.6100171 0 0"/>
        <default class="mount_rotation">
          <joint type="hinge" axis="0 0 1" stiffness="207.4097365 0 0" damping="0.1980617088 0 0"/>
        </default>
      </default>
      <!-- Frame joints: no spring, no damper; the frame is moved by its motors only. -->
      <default class="frame_joint">
        <joint type="slide" stiffness="0 0 0" damping="0 0 0"/>
      </default>
      <!-- Massless, collision-free appearance (inertias are explicit on every body). -->
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="casting" rgba="0.58 0.60 0.62 1" specular="0.3" shininess="0.3"/>
    <material name="platter" rgba="0.62 0.63 0.68 1" specular="0.9" shininess="0.9" reflectance="0.3"/>
    <material name="hub" rgba="0.55 0.56 0.58 1" specular="0.6" shininess="0.6"/>
    <material name="magnet" rgba="0.18 0.18 0.20 1" specular="0.2"/>
    <material name="coil" rgba="0.78 0.45 0.20 1" specular="0.5" shininess="0.5"/>
    <material name="arm" rgba="0.62 0.64 0.68 1" specular="0.5" shininess="0.5"/>
    <material name="slider" rgba="0.10 0.10 0.12 1"/>
    <material name="pcb" rgba="0.10 0.42 0.20 1"/>
    <material name="rubber" rgba="0.08 0.08 0.08 1"/>
    <material name="steel" rgba="0.35 0.40 0.48 1" specular="0.4"/>
    <material name="sensor" rgba="0.85 0.65 0.10 1"/>
  </asset>

  <worldbody>
    <!-- Supporting frame: side rails with the four rubber shock mounts. -->
    <body name="frame" childclass="drive">
      <!-- Frame plus shaker table (cfg.frame): m_s = 1.0e5 kg, CoM on the mount centre so
           a force at the origin translates it without turning it; izz = I_s = 1.0e3 kg m^2
           about the mount centre. ixx = iyy = 0.6 izz (out-of-plane values are never
           exercised; they only have to satisfy the triangle inequality). -->
      <inertial mass="100000" pos="0 0 0" fullinertia="600 600 1000 0 0 0"/>
      <joint name="frame_x" class="frame_joint" axis="1 0 0"/>
      <joint name="frame_y" class="frame_joint" axis="0 1 0"/>
      <joint name="frame_theta" class="frame_joint" type="hinge" axis="0 0 1"/>
      <site name="frame_site" pos="0 0 0"/>
      <geom class="visual" type="box" size="0.005 0.12 0.012" pos="-0.088 0 -0.008" material="steel"/>
      <geom class="visual" type="box" size="0.005 0.12 0.012" pos="0.088 0 -0.008" material="steel"/>
      <geom class="visual" type="box" size="0.083 0.005 0.003" pos="0 -0.115 -0.017" material="steel"/>
      <geom class="visual" type="box" size="0.083 0.005 0.003" pos="0 0.115 -0.017" material="steel"/>
      <geom class="visual" type="cylinder" size="0.0055" fromto="-0.083 -0.065 0 -0.075 -0.065 0" material="rubber"/>
      <geom class="visual" type="cylinder" size="0.0055" fromto="-0.083 0.065 0 -0.075 0.065 0" material="rubber"/>
      <geom class="visual" type="cylinder" size="0.0055" fromto="0.075 -0.065 0 0.083 -0.065 0" material="rubber"/>
      <geom class="visual" type="cylinder" size="0.0055" fromto="0.075 0.065 0 0.083 0.065 0" material="rubber"/>

      <!-- Head/disk assembly: casting, spindle with three 130 mm platters, VCM magnets,
           actuator bearing, circuit board, accelerometer pair. Joint origin = mount centre. -->
      <body name="hda">
        <!-- HDA without the arm: m_h = m - m_arm = 2.54 - 0.03 = 2.51 kg.
             CoM chosen so that the assembly CoM is (com_x, com_y) = (-5, +5) mm:
             c_h = (m c - m_arm p) / m_h
                 = (2.54 (-0.005, 0.005) - 0.03 (0.045, -0.035)) / 2.51
                 = (-5.597609562e-3, 5.478087649e-3) m.
             izz about c_h = I - m_arm |p|^2 - m_h |c_h|^2
                 = 9.34e-4 - 0.03 * 3.25e-3 - 2.51 * 6.134271e-5
                 = 6.825298805e-4 kg m^2,
             so that with the arm as a point mass on its axis (the arm's own izz = I_act
             goes with the absolute arm angle) the assembly has I = 9.34e-4 kg m^2 about
             the mount centre. ixx = iyy = 0.6 izz (plate-like; never exercised). -->
        <inertial mass="2.51" pos="-0.005597609562 0.005478087649 0.012"
                  fullinertia="0.0004095179283 0.0004095179283 0.0006825298805 0 0 0"/>
        <joint name="hda_x" class="mount" axis="1 0 0"/>
        <joint name="hda_y" class="mount" axis="0 1 0"/>
        <joint name="hda_theta" class="mount_rotation"/>
        <site name="hda_centre" pos="0 0 0"/>
        <!-- Where the hammer motors act (see <actuator>): the mount centre, HDA axes. -->
        <site name="hammer" pos="0 0 0"/>
        <!-- Accelerometer pair, s = 50 mm apart along x, both measuring along +y
             (site x axis = world y): (a_A - a_B) / s = HDA angular acceleration. -->
        <site name="accel_a" pos="-0.015 -0.075 0.002" xyaxes="0 1 0 -1 0 0"/>
        <site name="accel_b" pos="-0.065 -0.075 0.002" xyaxes="0 1 0 -1 0 0"/>
        <geom class="visual" type="box" size="0.073 0.1015 0.003" pos="0 0 -0.005" material="casting"/>
        <geom class="visual" type="box" size="0.002 0.1015 0.006" pos="-0.071 0 0.004" material="casting"/>
        <geom class="visual" type="box" size="0.002 0.1015 0.006" pos="0.071 0 0.004" material="casting"/>
        <geom class="visual" type="box" size="0.073 0.002 0.006" pos="0 -0.0995 0.004" material="casting"/>
        <geom class="visual" type="box" size="0.073 0.002 0.006" pos="0 0.0995 0.004" material="casting"/>
        <geom class="visual" type="box" size="0.070 0.098 0.0008" pos="0 0 -0.0095" material="pcb"/>
        <geom class="visual" type="box" size="0.001 0.008 0.006" pos="-0.074 -0.065 0" material="casting"/>
        <geom class="visual" type="box" size="0.001 0.008 0.006" pos="-0.074 0.065 0" material="casting"/>
        <geom class="visual" type="box" size="0.001 0.008 0.006" pos="0.074 -0.065 0" material="casting"/>
        <geom class="visual" type="box" size="0.001 0.008 0.006" pos="0.074 0.065 0" material="casting"/>
        <geom class="visual" type="cylinder" size="0.022 0.001" pos="-0.004 0.03 -0.001" material="hub"/>
        <geom class="visual" type="cylinder" size="0.02 0.0165" pos="-0.004 0.03 0.0145" material="hub"/>
        <geom class="visual" type="cylinder" size="0.065 0.00095" pos="-0.004 0.03 0.008" material="platter"/>
        <geom class="visual" type="cylinder" size="0.065 0.00095" pos="-0.004 0.03 0.017" material="platter"/>
        <geom class="visual" type="cylinder" size="0.065 0.00095" pos="-0.004 0.03 0.026" material="platter"/>
        <geom class="visual" type="cylinder" size="0.014 0.0015" pos="-0.004 0.03 0.0325" material="hub"/>
        <geom class="visual" type="cylinder" size="0.004 0.019" pos="0.045 -0.035 0.017" material="hub"/>
        <geom class="visual" type="box" size="0.021 0.014 0.003" pos="0.045 -0.062 0.011" material="magnet"/>
        <geom class="visual" type="box" size="0.021 0.014 0.003" pos="0.045 -0.062 0.023" material="magnet"/>
        <geom class="visual" type="box" size="0.021 0.002 0.009" pos="0.045 -0.0785 0.017" material="magnet"/>
        <geom class="visual" type="box" size="0.003 0.003 0.003" pos="-0.015 -0.075 0.001" material="sensor"/>
        <geom class="visual" type="box" size="0.003 0.003 0.003" pos="-0.065 -0.075 0.001" material="sensor"/>

        <!-- Actuator: E-block with six heads, coil on the far side of the bearing.
             Bearing at p = (pivot_x, pivot_y) = (45, -35) mm; heads 65 mm from the
             bearing, over the platters at 49 mm from the spindle axis. -->
        <body name="arm" pos="0.045 -0.035 0">
          <!-- Balanced arm: m_arm = 0.03 kg with its CoM on the bearing axis;
               izz = I_act = 9.8122e-5 kg m^2 about that axis. ixx = iyy = 0.6 izz. -->
          <inertial mass="0.03" pos="0 0 0.017" fullinertia="5.88732e-05 5.88732e-05 9.8122e-05 0 0 0"/>
          <joint name="arm_hinge" type="hinge" axis="0 0 1" stiffness="0 0 0" damping="0 0 0"/>
          <site name="head" pos="0 0.065 0.0272"/>
          <geom class="visual" type="cylinder" size="0.008 0.0155" pos="0 0 0.0175" material="arm"/>
          <geom class="visual" type="box" size="0.004 0.018 0.0009" pos="0 0.022 0.004" material="arm"/>
          <geom class="visual" type="box" size="0.004 0.018 0.0009" pos="0 0.022 0.0125" material="arm"/>
          <geom class="visual" type="box" size="0.004 0.018 0.0009" pos="0 0.022 0.0215" material="arm"/>
          <geom class="visual" type="box" size="0.004 0.018 0.0009" pos="0 0.022 0.0305" material="arm"/>
          <geom class="visual" type="box" size="0.0025 0.0115 0.00015" pos="0 0.0515 0.0062" material="arm"/>
          <geom class="visual" type="box" size="0.0025 0.0115 0.00015" pos="0 0.0515 0.0098" material="arm"/>
          <geom class="visual" type="box" size="0.0025 0.0115 0.00015" pos="0 0.0515 0.0152" material="arm"/>
          <geom class="visual" type="box" size="0.0025 0.0115 0.00015" pos="0 0.0515 0.0188" material="arm"/>
          <geom class="visual" type="box" size="0.0025 0.0115 0.00015" pos="0 0.0515 0.0242" material="arm"/>
          <geom class="visual" type="box" size="0.0025 0.0115 0.00015" pos="0 0.0515 0.0278" material="arm"/>
          <geom class="visual" type="box" size="0.0014 0.0016 0.00025" pos="0 0.065 0.0068" material="slider"/>
          <geom class="visual" type="box" size="0.0014 0.0016 0.00025" pos="0 0.065 0.0092" material="slider"/>
          <geom class="visual" type="box" size="0.0014 0.0016 0.00025" pos="0 0.065 0.0158" material="slider"/>
          <geom class="visual" type="box" size="0.0014 0.0016 0.00025" pos="0 0.065 0.0182" material="slider"/>
          <geom class="visual" type="box" size="0.0014 0.0016 0.00025" pos="0 0.065 0.0248" material="slider"/>
          <geom class="visual" type="box" size="0.0014 0.0016 0.00025" pos="0 0.065 0.0272" material="slider"/>
          <geom class="visual" type="box" size="0.006 0.006 0.0015" pos="0 -0.011 0.017" material="arm"/>
          <geom class="visual" type="box" size="0.014 0.010 0.0018" pos="0 -0.026 0.017" material="coil"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- x-y coupling of K and B. Length l = x - y; stiffness c_k k and damping c_b b give
         the energy (c_k k / 2)(x - y)^2, i.e. +c_k k on the diagonal and -c_k k off it.
         The mount joints carry k (1 - c_k) and b (1 - c_b), so the diagonal stays k, b:
         c_k k = 0.05 * 122837.0964 = 6141.854819 N/m,
         c_b b = 0.035 * 223.4300695 = 7.820052433 N s/m.
         (For c < 0 build_model uses coef +1 on hda_y and |c|.) -->
    <fixed name="mount_xy" stiffness="6141.854819 0 0" damping="7.820052433 0 0" springlength="0">
      <joint joint="hda_x" coef="1"/>
      <joint joint="hda_y" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- VCM: control = coil current in A, torque = K_t i on the arm, reaction -K_t i on
         the HDA (the hinge joins them). ctrlrange = +-cfg.servo.current_limit_a. -->
    <motor name="vcm" joint="arm_hinge" gear="0.25839" ctrlrange="-0.35 0.35"/>
    <!-- Frame drive (mounted frame only): force in N, torque in N m at the mount centre. -->
    <motor name="frame_fx" joint="frame_x" gear="1"/>
    <motor name="frame_fy" joint="frame_y" gear="1"/>
    <motor name="frame_tz" joint="frame_theta" gear="1"/>
    <!-- Hammer (finite-contact taps on the HDA, both frame modes): force in N along the
         HDA's x and y and torque in N m about z, at the site hammer (the mount centre).
         A force (fx, fy) at a point (X, Y) of the HDA is fx, fy plus tz = X fy - Y fx.
         No ctrlrange: the scenario sets the pulse; zero otherwise. -->
    <motor name="hammer_fx" site="hammer" gear="1 0 0 0 0 0"/>
    <motor name="hammer_fy" site="hammer" gear="0 1 0 0 0 0"/>
    <motor name="hammer_tz" site="hammer" gear="0 0 0 0 0 1"/>
  </actuator>

  <sensor>
    <accelerometer name="accel_a" site="accel_a"/>
    <accelerometer name="accel_b" site="accel_b"/>
    <jointpos name="arm_angle" joint="arm_hinge"/>
    <jointvel name="arm_velocity" joint="arm_hinge"/>
    <jointpos name="hda_x_pos" joint="hda_x"/>
    <jointpos name="hda_y_pos" joint="hda_y"/>
    <jointpos name="hda_theta_pos" joint="hda_theta"/>
    <actuatorfrc name="vcm_current" actuator="vcm"/>
    <!-- World-frame linear and angular acceleration of the frame at the mount centre. -->
    <framelinacc name="frame_acc" objtype="site" objname="frame_site"/>
    <frameangacc name="frame_angacc" objtype="site" objname="frame_site"/>
  </sensor>

  <keyframe>
    <!-- Equilibrium: mounts undeflected, arm at its rest angle, everything still.
         qpos = frame_x frame_y frame_theta hda_x hda_y hda_theta arm_hinge;
         ctrl = vcm frame_fx frame_fy frame_tz hammer_fx hammer_fy hammer_tz. -->
    <key name="rest" qpos="0 0 0 0 0 0 0" qvel="0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
