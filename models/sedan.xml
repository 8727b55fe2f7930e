<!--
  rco ego sedan: a mid-size front-wheel-drive sedan on a planar base.

  Size 4.6 x 1.85 x 1.45 m, 1500 kg, wheelbase 2.70 m, 60/40 static axle loads.
  The body frame sits on the ground under the centre of mass, x forward, y left, z up.

  Degrees of freedom: slide x, slide y, hinge z (a planar base). The car is driven only
  through the four site actuators below: a longitudinal and a lateral force at each axle,
  in the car frame. rco's single-track tyre model (src/vehicle/tyre_model.rs) turns the
  paper's action [throttle, brake, steer] into those four forces each physics step, bounded
  by engine power, tyre-road friction (mu from the world) and the steering limits declared
  in <custom> below. The actuator ctrlrange is a hard cap of 1.25 x the axle's static load
  times g, far above what the tyre model asks for, so MuJoCo itself bounds every force.

  Collision bits: the shell has contype 1 (touches the world's static geoms) and conaffinity
  3 (also touched by actors, whose geoms have contype 2 and conaffinity 0, so that actors
  touch the ego but not each other or the scenery: MuJoCo then skips those pairs).

  This file is included by the worlds (MJCF <include>); it only declares names prefixed
  with "ego" or "sedan_".
-->
<mujoco model="sedan">
  <custom>
    <!-- Powertrain: wheel power and the largest tractive force (engine torque / tyre). -->
    <numeric name="sedan_drive_power_w" data="88000"/>
    <numeric name="sedan_drive_force_max_n" data="5400"/>
    <!-- Brakes: hydraulic capacity (above the friction limit, so brake=1 saturates the tyres; the
         tyre model's ABS holds a saturated wheel where it keeps steering). -->
    <numeric name="sedan_brake_force_max_n" data="18000"/>
    <numeric name="sedan_brake_front_share" data="0.6"/>
    <!-- Steering: road-wheel angle at full lock and the steering rate limit. -->
    <numeric name="sedan_max_steer_rad" data="0.6109"/>
    <numeric name="sedan_steer_rate_rad_per_s" data="1.2"/>
    <!-- Tyres: cornering stiffness per axle (N/rad). -->
    <numeric name="sedan_cornering_stiffness_front_n_per_rad" data="95000"/>
    <numeric name="sedan_cornering_stiffness_rear_n_per_rad" data="110000"/>
    <!-- Resistances: drag area Cd*A (m^2), rolling coefficient. -->
    <numeric name="sedan_drag_area_m2" data="0.64"/>
    <numeric name="sedan_rolling_coefficient" data="0.012"/>
  </custom>

  <asset>
    <material name="sedan_paint" rgba="0.62 0.08 0.10 1" specular="0.6" shininess="0.6" reflectance="0.05"/>
    <material name="sedan_glass" rgba="0.10 0.13 0.16 1" specular="0.9" shininess="0.9"/>
    <material name="sedan_tyre" rgba="0.06 0.06 0.06 1" specular="0.1"/>
    <material name="sedan_trim" rgba="0.15 0.15 0.15 1"/>
    <material name="sedan_lamp" rgba="1.0 0.95 0.8 1" emission="0.6"/>
    <material name="sedan_taillamp" rgba="0.8 0.05 0.05 1" emission="0.4"/>
  </asset>

  <worldbody>
    <body name="ego" pos="0 0 0">
      <joint name="ego_x" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <joint name="ego_y" type="slide" axis="0 1 0" damping="0" armature="0"/>
      <joint name="ego_yaw" type="hinge" axis="0 0 1" damping="0" armature="0"/>
      <!-- Centre of mass 0.55 m up; yaw inertia of a mid-size sedan. -->
      <inertial pos="0 0 0.55" mass="1500" diaginertia="550 2400 2600"/>

      <!-- Collision shell: lower body and cabin (4.6 m long, front bumper at +2.03 m). -->
      <geom name="ego_body" type="box" size="2.3 0.925 0.34" pos="-0.27 0 0.50"
            material="sedan_paint" contype="1" conaffinity="3" mass="0" friction="0.5 0.005 0.0001"/>
      <geom name="ego_cabin" type="box" size="1.25 0.82 0.30" pos="-0.45 0 1.15"
            material="sedan_glass" contype="1" conaffinity="3" mass="0"/>
      <!-- Visual details (no collisions). -->
      <geom name="ego_roof" type="box" size="0.95 0.80 0.02" pos="-0.50 0 1.44"
            material="sedan_paint" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_bumper_f" type="box" size="0.05 0.90 0.10" pos="2.00 0 0.35"
            material="sedan_trim" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_bumper_r" type="box" size="0.05 0.90 0.10" pos="-2.54 0 0.35"
            material="sedan_trim" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_headlamp_l" type="box" size="0.03 0.18 0.05" pos="2.02 0.65 0.62"
            material="sedan_lamp" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_headlamp_r" type="box" size="0.03 0.18 0.05" pos="2.02 -0.65 0.62"
            material="sedan_lamp" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_taillamp_l" type="box" size="0.03 0.20 0.05" pos="-2.56 0.65 0.70"
            material="sedan_taillamp" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_taillamp_r" type="box" size="0.03 0.20 0.05" pos="-2.56 -0.65 0.70"
            material="sedan_taillamp" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_wheel_fl" type="cylinder" size="0.32 0.11" pos="1.08 0.80 0.32" euler="90 0 0"
            material="sedan_tyre" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_wheel_fr" type="cylinder" size="0.32 0.11" pos="1.08 -0.80 0.32" euler="90 0 0"
            material="sedan_tyre" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_wheel_rl" type="cylinder" size="0.32 0.11" pos="-1.62 0.80 0.32" euler="90 0 0"
            material="sedan_tyre" contype="0" conaffinity="0" mass="0" group="1"/>
      <geom name="ego_wheel_rr" type="cylinder" size="0.32 0.11" pos="-1.62 -0.80 0.32" euler="90 0 0"
            material="sedan_tyre" contype="0" conaffinity="0" mass="0" group="1"/>

      <!-- Headlights: low beams, always on (they matter at night and in rain). -->
      <light name="ego_headlight_l" pos="2.05 0.65 0.65" dir="1 0 -0.08" directional="false" cutoff="28" exponent="6"
             diffuse="0.9 0.88 0.8" specular="0.1 0.1 0.1" attenuation="1 0.01 0.0008" castshadow="false"/>
      <light name="ego_headlight_r" pos="2.05 -0.65 0.65" dir="1 0 -0.08" directional="false" cutoff="28" exponent="6"
             diffuse="0.9 0.88 0.8" specular="0.1 0.1 0.1" attenuation="1 0.01 0.0008" castshadow="false"/>
      <!-- Axle centres: where the tyre forces act. -->
      <site name="ego_front_axle" pos="1.08 0 0.32" size="0.05"/>
      <site name="ego_rear_axle" pos="-1.62 0 0.32" size="0.05"/>
      <!-- Contact patches, for the turning-circle measurement. -->
      <site name="ego_patch_fl" pos="1.08 0.80 0" size="0.03"/>
      <site name="ego_patch_fr" pos="1.08 -0.80 0" size="0.03"/>
      <!-- Inertial measurement unit at the centre of mass. -->
      <site name="ego_imu" pos="0 0 0.55" size="0.03"/>

      <!-- Camera rig: a front camera on a short mast at the front edge of the roof line (clear of
           the bonnet at the bottom of its view), two mirror cameras yawed +-60 degrees.
           fovy 83.6 deg gives a 100 deg horizontal field of view at a 4:3 aspect. -->
      <camera name="ego_cam_front" pos="1.30 0 1.40" xyaxes="0 -1 0 0 0 1" fovy="83.6"/>
      <camera name="ego_cam_left" pos="0.80 0.98 1.12" xyaxes="0.8660 -0.5 0 0 0 1" fovy="83.6"/>
      <camera name="ego_cam_right" pos="0.80 -0.98 1.12" xyaxes="-0.8660 -0.5 0 0 0 1" fovy="83.6"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="ego_front_long" site="ego_front_axle" gear="1 0 0 0 0 0" ctrllimited="true" ctrlrange="-11000 11000"/>
    <motor name="ego_front_lat" site="ego_front_axle" gear="0 1 0 0 0 0" ctrllimited="true" ctrlrange="-11000 11000"/>
    <motor name="ego_rear_long" site="ego_rear_axle" gear="1 0 0 0 0 0" ctrllimited="true" ctrlrange="-7400 7400"/>
    <motor name="ego_rear_lat" site="ego_rear_axle" gear="0 1 0 0 0 0" ctrllimited="true" ctrlrange="-7400 7400"/>
  </actuator>

  <sensor>
    <accelerometer name="ego_accelerometer" site="ego_imu"/>
    <gyro name="ego_gyro" site="ego_imu"/>
    <velocimeter name="ego_velocimeter" site="ego_imu"/>
  </sensor>
</mujoco>
