<!-- Bilateral tele-surgery scene: the arm of arm/arm.xml attached twice, as
     master/ and slave/, side by side in the x-z plane, and a compliant tissue
     body in the slave's workspace. MuJoCo contacts are disabled: the tissue
     model of telesurg/tissue.py supplies the contact force. -->
<mujoco model="telesurg">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <visual>
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="0"/>
  </visual>

  <asset>
    <model name="arm" file="arm/arm.xml"/>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.93 0.95 0.98" rgb2="0.55 0.62 0.72" width="256" height="256"/>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.82 0.84 0.87" rgb2="0.76 0.78 0.81" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="8 8" reflectance="0.05"/>
    <material name="tissue" rgba="0.78 0.3 0.32 1" specular="0.25" shininess="0.3"/>
    <material name="pedestal" rgba="0.35 0.37 0.4 1"/>
  </asset>

  <default>
    <default class="tissue">
      <geom contype="0" conaffinity="0" group="2" material="tissue"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0 -3 3" dir="0 1 -1" directional="true" diffuse="0.7 0.7 0.7"/>
    <light name="fill" pos="0 3 2" dir="0 -1 -0.6" directional="true" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
    <geom name="floor" type="plane" pos="0 0 -0.9" size="3 2 0.05" material="floor" contype="0" conaffinity="0"/>
    <camera name="front" pos="0 -3.6 0.05" xyaxes="1 0 0 0 0 1" fovy="40"/>

    <geom name="master/pedestal" type="box" pos="-1.2 0 -0.47" size="0.06 0.06 0.43" material="pedestal" contype="0" conaffinity="0"/>
    <frame name="master/mount" pos="-1.2 0 0">
      <attach model="arm" body="link1" prefix="master/"/>
    </frame>

    <geom name="slave/pedestal" type="box" pos="0.2 0 -0.47" size="0.06 0.06 0.43" material="pedestal" contype="0" conaffinity="0"/>
    <frame name="slave/mount" pos="0.2 0 0">
      <attach model="arm" body="link1" prefix="slave/"/>
    </frame>

    <!-- Tissue: a slab on a stiff servo (slide joint along the surface
         normal). The runner places it under the slave tip and drives it with
         the heart motion; the tissue force's reaction acts on it. -->
    <body name="tissue" pos="1.17 0 0.05">
      <joint name="tissue/heave" type="slide" axis="0 0 1" damping="0" limited="false"/>
      <inertial pos="0 0 0" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="tissue" class="tissue" type="ellipsoid" pos="0 0 -0.06" size="0.16 0.12 0.06"/>
      <site name="tissue/surface" pos="0 0 0" size="0.01"/>
    </body>
  </worldbody>

  <actuator>
    <position name="tissue/drive" joint="tissue/heave" kp="2000" kv="40" ctrllimited="false"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0.3 0.2 -0.2 0.5 0" ctrl="0 0 0 0 0"/>
  </keyframe>
</mujoco>
