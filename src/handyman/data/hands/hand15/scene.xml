<!-- The hand with a table, a rod for 2-, 3- and 5-finger grasps and a pistol-grip tool.
     Sources of every number: README.md. -->
<mujoco model="hand15 scene">
  <include file="hand.xml"/>

  <statistic center="0.06 0 0.14" extent="0.3"/>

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
      <!-- Objects collide with the hand (bit 1) and the table (bit 2); rolling friction
           keeps a dropped rod from rolling away. -->
      <geom contype="3" conaffinity="3" condim="6" friction="1 0.005 0.001" solref="0.002 1"/>
    </default>
    <default class="look">
      <geom contype="0" conaffinity="0" rgba="0.3 0.3 0.33 1"/>
    </default>
    <default class="carrier">
      <!-- Holds an object where the controller or the presenter wants it: as stiff as a
           1 ms step allows (time constant 2 dt). -->
      <equality solref="0.002 1" solimp="0.95 0.99 0.001"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.4 -0.3 0.6" dir="-0.5 0.4 -0.8" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" pos="0 0 -0.08" material="floor"
          contype="2" conaffinity="2" solref="0.004 1"/>
    <geom name="table" type="box" size="0.14 0.16 0.01" pos="0.17 0 0.03" rgba="0.55 0.45 0.35 1"
          contype="2" conaffinity="2" solref="0.004 1"/>

    <body name="view" pos="0.05 0 0.15"/>
    <camera name="front" pos="0.27 -0.17 0.26" mode="targetbody" target="view"/>
    <camera name="side" pos="0.06 -0.34 0.19" mode="targetbody" target="view"/>
    <camera name="top" pos="0.2 0.02 0.4" mode="targetbody" target="view"/>

    <!-- The rod: 16 mm thick, 80 mm long, 50 g, presented at its home pose in front of the
         palm (model.OBJECT_HOME). -->
    <body name="rod" pos="0.0565 0.005 0.1684">
      <freejoint name="rod"/>
      <geom class="object" name="rod" type="cylinder" size="0.008 0.04" zaxis="0 1 0" mass="0.05"
            rgba="0.85 0.55 0.15 1"/>
    </body>
    <body name="rod_carrier" mocap="true" pos="0.0565 0.005 0.1684"/>

    <!-- The pistol-grip tool, parked on the table: a handle (a shorter rod), a sprung
         trigger just past the handle's end under the index finger, and a head with a
         barrel that only show. -->
    <body name="pistol" pos="0.2 0.08 0.048">
      <freejoint name="pistol"/>
      <geom class="object" name="pistol_handle" type="cylinder" size="0.008 0.035"
            pos="0 -0.01 0" zaxis="0 1 0" mass="0.12" rgba="0.25 0.3 0.6 1"/>
      <geom class="look" name="pistol_bridge" type="box" size="0.006 0.012 0.004"
            pos="0 0.035 -0.012" mass="0.01"/>
      <geom class="look" name="pistol_head" type="box" size="0.012 0.01 0.014"
            pos="0.004 0.055 0.002" mass="0.04" rgba="0.25 0.3 0.6 1"/>
      <geom class="look" name="pistol_barrel" type="cylinder" size="0.007 0.03"
            pos="0.046 0.055 0.006" zaxis="1 0 0" mass="0.02"/>
      <!-- Its face lies on the handle's radius at the index finger's contact point
           (model.GRASPS["pistol"]); it slides inwards against a 60 N/m spring preloaded 0.3 N against its stop. -->
      <body name="trigger" pos="-0.00166 0.036 0.00364" zaxis="-0.41524 0 0.90971">
        <joint name="trigger" type="slide" axis="0 0 -1" range="0 0.016" stiffness="60" springref="-0.005"
               damping="2" armature="0.02"/>
        <geom class="object" name="trigger" type="box" size="0.006 0.005 0.004" mass="0.005"
              rgba="0.8 0.15 0.15 1"/>
      </body>
    </body>
    <body name="pistol_carrier" mocap="true" pos="0.0565 0.005 0.1684"/>
  </worldbody>

  <equality>
    <weld class="carrier" name="rod_hold" body1="rod" body2="rod_carrier" relpose="0 0 0 1 0 0 0"/>
    <weld class="carrier" name="pistol_hold" body1="pistol" body2="pistol_carrier"
          relpose="0 0 0 1 0 0 0" active="false"/>
  </equality>
</mujoco>
