<!-- A 16-DoF four-fingered hand after the Allegro Hand v3. Written by
     scripts/allegro16_files.py; sources of every number: README.md. -->
<mujoco model="allegro16">
  <compiler angle="radian" eulerseq="XYZ" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <default>
    <default class="hand">
      <!-- The hand collides with objects only: no self-collision, no table (as hand15). -->
      <geom contype="1" conaffinity="0" friction="1 0.005 0.0001" solref="0.002 1" rgba="0.2 0.2 0.2 1"/>
      <joint damping="0.05" armature="0.0001"/>
      <position kp="30" dampratio="1"/>
      <default class="abd_f">
        <joint axis="1 0 0" range="-0.47 0.47"/>
        <position ctrlrange="-0.47 0.47" forcerange="-0.7 0.7"/>
      </default>
      <default class="abd_t">
        <joint axis="1 0 0" range="-0.105 1.163"/>
        <position ctrlrange="-0.105 1.163" forcerange="-0.7 0.7"/>
      </default>
      <default class="mcp_f">
        <joint axis="0 -1 0" range="-0.196 1.61"/>
        <position ctrlrange="-0.196 1.61" forcerange="-0.7 0.7"/>
      </default>
      <default class="mcp_t">
        <joint axis="0 -1 0" range="-0.189 1.644"/>
        <position ctrlrange="-0.189 1.644" forcerange="-0.7 0.7"/>
      </default>
      <default class="pip_f">
        <joint axis="0 -1 0" range="-0.174 1.618"/>
        <position ctrlrange="-0.174 1.618" forcerange="-0.7 0.7"/>
      </default>
      <default class="pip_t">
        <joint axis="0 -1 0" range="-0.162 1.719"/>
        <position ctrlrange="-0.162 1.719" forcerange="-0.7 0.7"/>
      </default>
      <default class="dip">
        <joint axis="0 -1 0" range="-0.174 1.618"/>
      </default>
      <default class="knuckle">
        <geom type="sphere" size="0.0098"/>
      </default>
      <default class="link">
        <geom type="capsule" size="0.012"/>
      </default>
      <default class="tip">
        <geom type="sphere" size="0.012" rgba="0.9 0.9 0.9 1"/>
        <site size="0.003" rgba="0.9 0.3 0.2 1" group="3"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="hand">
      <inertial pos="-0.0093 0 -0.0475" mass="0.4154" diaginertia="0.0004 0.00033 0.00012"/>
      <geom name="palm" type="box" size="0.0204 0.0565 0.0475" pos="-0.0093 0 -0.0475"/>
      <geom name="wrist" type="cylinder" size="0.03 0.02" pos="-0.0093 0 -0.115" contype="0"/>
      <site name="palm" pos="0.0111 0 -0.0475" size="0.004" group="3"/>
      <body name="index_base" pos="0 0.044929355 0.014795593" euler="1.57079633 -1.48352982 1.57079633">
        <body name="index_knuckle">
          <inertial pos="0 0 0" mass="0.0119" diaginertia="1e-6 1e-6 6.5e-7"/>
          <joint class="abd_f" name="index_abd"/>
          <geom class="knuckle" name="index_knuckle"/>
          <body name="index_proximal">
            <inertial pos="0.027 0 0" mass="0.065" diaginertia="8e-6 2.2e-5 2.2e-5"/>
            <joint class="mcp_f" name="index_mcp"/>
            <geom class="link" name="index_proximal" fromto="0 0 0 0.054 0 0"/>
            <body name="index_medial" pos="0.054 0 0">
              <inertial pos="0.0192 0 0" mass="0.0355" diaginertia="4e-6 9e-6 9e-6"/>
              <joint class="pip_f" name="index_pip"/>
              <geom class="link" name="index_medial" fromto="0 0 0 0.0384 0 0"/>
              <body name="index_distal" pos="0.0384 0 0">
                <inertial pos="0.0145 0 0" mass="0.0096" diaginertia="1.3e-6 1.3e-6 5e-7"/>
                <joint class="dip" name="index_dip"/>
                <geom class="link" name="index_distal" fromto="0 0 0 0.029 0 0"/>
                <geom class="tip" name="index_tipgeom" pos="0.029 0 0"/>
                <site class="tip" name="index_tip" pos="0.029 0 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="middle_base" pos="0 0 0.0171" euler="3.14159265 -1.57079633 0">
        <body name="middle_knuckle">
          <inertial pos="0 0 0" mass="0.0119" diaginertia="1e-6 1e-6 6.5e-7"/>
          <joint class="abd_f" name="middle_abd"/>
          <geom class="knuckle" name="middle_knuckle"/>
          <body name="middle_proximal">
            <inertial pos="0.027 0 0" mass="0.065" diaginertia="8e-6 2.2e-5 2.2e-5"/>
            <joint class="mcp_f" name="middle_mcp"/>
            <geom class="link" name="middle_proximal" fromto="0 0 0 0.054 0 0"/>
            <body name="middle_medial" pos="0.054 0 0">
              <inertial pos="0.0192 0 0" mass="0.0355" diaginertia="4e-6 9e-6 9e-6"/>
              <joint class="pip_f" name="middle_pip"/>
              <geom class="link" name="middle_medial" fromto="0 0 0 0.0384 0 0"/>
              <body name="middle_distal" pos="0.0384 0 0">
                <inertial pos="0.0145 0 0" mass="0.0096" diaginertia="1.3e-6 1.3e-6 5e-7"/>
                <joint class="dip" name="middle_dip"/>
                <geom class="link" name="middle_distal" fromto="0 0 0 0.029 0 0"/>
                <geom class="tip" name="middle_tipgeom" pos="0.029 0 0"/>
                <site class="tip" name="middle_tip" pos="0.029 0 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="ring_base" pos="0 -0.044929355 0.014795593" euler="-1.57079633 -1.48352982 -1.57079633">
        <body name="ring_knuckle">
          <inertial pos="0 0 0" mass="0.0119" diaginertia="1e-6 1e-6 6.5e-7"/>
          <joint class="abd_f" name="ring_abd"/>
          <geom class="knuckle" name="ring_knuckle"/>
          <body name="ring_proximal">
            <inertial pos="0.027 0 0" mass="0.065" diaginertia="8e-6 2.2e-5 2.2e-5"/>
            <joint class="mcp_f" name="ring_mcp"/>
            <geom class="link" name="ring_proximal" fromto="0 0 0 0.054 0 0"/>
            <body name="ring_medial" pos="0.054 0 0">
              <inertial pos="0.0192 0 0" mass="0.0355" diaginertia="4e-6 9e-6 9e-6"/>
              <joint class="pip_f" name="ring_pip"/>
              <geom class="link" name="ring_medial" fromto="0 0 0 0.0384 0 0"/>
              <body name="ring_distal" pos="0.0384 0 0">
                <inertial pos="0.0145 0 0" mass="0.0096" diaginertia="1.3e-6 1.3e-6 5e-7"/>
                <joint class="dip" name="ring_dip"/>
                <geom class="link" name="ring_distal" fromto="0 0 0 0.029 0 0"/>
                <geom class="tip" name="ring_tipgeom" pos="0.029 0 0"/>
                <site class="tip" name="ring_tip" pos="0.029 0 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="thumb_mount" pos="-0.0182 0.019333 -0.045987" quat="0.477714 -0.521334 -0.521334 -0.477714">
        <inertial pos="0 0 0" mass="0.0176" diaginertia="5e-6 5e-6 5e-6"/>
        <joint name="thumb_rotation" axis="-1 0 0" range="0.263 1.396"/>
        <geom name="thumb_mount" type="box" size="0.0179 0.017 0.02275" pos="-0.0179 0.009 0.0145"/>
        <body name="thumb_roll" pos="-0.027 0.005 0.0399">
          <body name="thumb_base" pos="0 0 0.0177" xyaxes="0 0 1 0 -1 0">
            <body name="thumb_knuckle">
              <inertial pos="0 0 0" mass="0.0119" diaginertia="1e-6 1e-6 6.5e-7"/>
              <joint class="abd_t" name="thumb_abd"/>
              <geom class="knuckle" name="thumb_knuckle"/>
              <body name="thumb_proximal">
                <inertial pos="0.0257 0 0" mass="0.065" diaginertia="8e-6 2.2e-5 2.2e-5"/>
                <joint class="mcp_t" name="thumb_mcp"/>
                <geom class="link" name="thumb_proximal" fromto="0 0 0 0.0514 0 0"/>
                <body name="thumb_medial" pos="0.0514 0 0">
                  <inertial pos="0.0215 0 0" mass="0.0355" diaginertia="4e-6 9e-6 9e-6"/>
                  <joint class="pip_t" name="thumb_pip"/>
                  <geom class="link" name="thumb_medial" fromto="0 0 0 0.043 0 0"/>
                  <geom class="tip" name="thumb_tipgeom" pos="0.043 0 0"/>
                  <site class="tip" name="thumb_tip" pos="0.043 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="palm" body2="thumb_mount"/>
  </contact>

  <equality>
    <!-- DIP = PIP: the controller commands the DIP as the PIP (hand.toml, coupled). -->
    <joint name="index_coupling" joint1="index_dip" joint2="index_pip" polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>
    <joint name="middle_coupling" joint1="middle_dip" joint2="middle_pip" polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>
    <joint name="ring_coupling" joint1="ring_dip" joint2="ring_pip" polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>
  </equality>

  <actuator>
    <position class="abd_t" name="thumb_abd" joint="thumb_abd"/>
    <position class="mcp_t" name="thumb_mcp" joint="thumb_mcp"/>
    <position class="pip_t" name="thumb_pip" joint="thumb_pip"/>
    <position class="abd_f" name="index_abd" joint="index_abd"/>
    <position class="mcp_f" name="index_mcp" joint="index_mcp"/>
    <position class="pip_f" name="index_pip" joint="index_pip"/>
    <position class="abd_f" name="middle_abd" joint="middle_abd"/>
    <position class="mcp_f" name="middle_mcp" joint="middle_mcp"/>
    <position class="pip_f" name="middle_pip" joint="middle_pip"/>
    <position class="abd_f" name="ring_abd" joint="ring_abd"/>
    <position class="mcp_f" name="ring_mcp" joint="ring_mcp"/>
    <position class="pip_f" name="ring_pip" joint="ring_pip"/>
    <!-- Holds the thumb's palm rotation at the hand file's fixed value. -->
    <position name="thumb_rotation" joint="thumb_rotation" ctrlrange="0.263 1.396" forcerange="-0.7 0.7"/>
  </actuator>
</mujoco>
