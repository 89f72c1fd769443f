<!-- The hand with a table, a rod for 2-, 3- and 5-finger grasps and a pistol-grip tool.
     Written by scripts/allegro16_files.py; sources of every number: README.md. -->
<mujoco model="allegro16 scene">
  <include file="hand.xml"/>

  <statistic center="0.05 0 0.0" extent="0.3"/>

  <visual>
    <global offwidth="640" offheight="480" azimuth="-35" elevation="-20"/>
    <quality shadowsize="1024"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.62 0.7 0.78" rgb2="0.16 0.18 0.22"
             width="16" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.34 0.37" rgb2="0.26 0.28 0.31"
             width="64" height="64"/>
    <material name="floor" texture="grid" texrepeat="6 6"/>
  </asset>

  <default>
    <default class="object">
      <geom contype="3" conaffinity="3" condim="6" friction="1 0.005 0.001" solref="0.002 1"/>
    </default>
    <default class="look">
      <geom contype="0" conaffinity="0" rgba="0.3 0.3 0.33 1"/>
    </default>
    <default class="carrier">
      <equality solref="0.002 1" solimp="0.95 0.99 0.001"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.4 -0.3 0.5" dir="-0.5 0.4 -0.8" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" pos="0 0 -0.22" material="floor"
          contype="2" conaffinity="2" solref="0.004 1"/>
    <geom name="table" type="box" size="0.14 0.16 0.01" pos="0.2 0 -0.11"
          rgba="0.55 0.45 0.35 1" contype="2" conaffinity="2" solref="0.004 1"/>

    <body name="view" pos="0.05 0 0.0"/>
    <camera name="front" pos="0.3 -0.2 0.12" mode="targetbody" target="view"/>
    <camera name="side" pos="0.06 -0.36 0.04" mode="targetbody" target="view"/>
    <camera name="top" pos="0.22 0.02 0.3" mode="targetbody" target="view"/>

    <body name="rod" pos="0.075 0 0.02">
      <freejoint name="rod"/>
      <geom class="object" name="rod" type="cylinder" size="0.015 0.06"
            pos="0 0 0" zaxis="0 1 0" mass="0.05" rgba="0.85 0.55 0.15 1"/>
    </body>
    <body name="rod_carrier" mocap="true" pos="0.075 0 0.02"/>

    <body name="pistol" pos="0.22 0.09 -0.085">
      <freejoint name="pistol"/>
      <geom class="object" name="pistol_handle" type="cylinder"
            size="0.015 0.04" pos="0 -0.02 0"
            zaxis="0 1 0" mass="0.12" rgba="0.25 0.3 0.6 1"/>
      <geom class="look" name="pistol_bridge" type="box" size="0.008 0.014 0.005"
            pos="0 0.032 -0.018" mass="0.01"/>
      <geom class="look" name="pistol_head" type="box" size="0.016 0.012 0.018"
            pos="0.004 0.054 0.002" mass="0.04" rgba="0.25 0.3 0.6 1"/>
      <geom class="look" name="pistol_barrel" type="cylinder" size="0.008 0.035"
            pos="0.055 0.054 0.006" zaxis="1 0 0" mass="0.02"/>
      <body name="trigger" pos="-0.00355618524 0.035 0.010409301" zaxis="-0.323289567 0 0.946300088">
        <joint name="trigger" type="slide" axis="0 0 -1" range="0 0.016"
               stiffness="60" springref="-0.005" damping="2" armature="0.02"/>
        <geom class="object" name="trigger" type="box" size="0.006 0.005 0.004" mass="0.005"
              rgba="0.8 0.15 0.15 1"/>
      </body>
    </body>
    <body name="pistol_carrier" mocap="true" pos="0.075 0 0.02"/>
  </worldbody>

  <equality>
    <weld class="carrier" name="rod_hold" body1="rod" body2="rod_carrier" relpose="0 0 0 1 0 0 0"/>
    <weld class="carrier" name="pistol_hold" body1="pistol" body2="pistol_carrier"
          relpose="0 0 0 1 0 0 0" active="false"/>
  </equality>
</mujoco>
