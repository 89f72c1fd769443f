<!-- A 15-DoF five-fingered hand after the DLR/HIT Hand II. Sources of every number: README.md. -->
<mujoco model="hand15">
  <compiler angle="radian" eulerseq="XYZ" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <default>
    <default class="hand">
      <!-- The hand collides with objects only: no self-collision, no table (see README). -->
      <geom contype="1" conaffinity="0" friction="1 0.005 0.0001" solref="0.002 1" rgba="0.82 0.83 0.86 1"/>
      <joint axis="0 0 1" damping="0.05" armature="0.0001"/>
      <position kp="30" dampratio="1"/>
      <default class="abd">
        <joint range="-0.261799 0.261799"/>
        <position ctrlrange="-0.261799 0.261799" forcerange="-1.15 1.15"/>
      </default>
      <default class="mcp">
        <joint range="0 1.48353"/>
        <position ctrlrange="0 1.48353" forcerange="-1.15 1.15"/>
      </default>
      <default class="pip">
        <joint range="0 1.13446"/>
        <position ctrlrange="0 1.13446" forcerange="-0.6 0.6"/>
      </default>
      <default class="dip">
        <joint range="0 1.13446"/>
      </default>
      <default class="cover">
        <geom type="capsule" size="0.009 0.01" pos="-0.012 0 0" zaxis="1 0 0" rgba="0.35 0.36 0.4 1"/>
      </default>
      <default class="knuckle">
        <geom type="sphere" size="0.009" rgba="0.35 0.36 0.4 1"/>
      </default>
      <default class="proximal">
        <geom type="capsule" size="0.008 0.0275" pos="0.0275 0 0" zaxis="1 0 0"/>
      </default>
      <default class="medial">
        <geom type="capsule" size="0.008 0.0125" pos="0.0125 0 0" zaxis="1 0 0"/>
      </default>
      <default class="distal">
        <geom type="capsule" size="0.008 0.0135" pos="0 0.0135 0" zaxis="0 1 0" rgba="0.55 0.7 0.85 1"/>
      </default>
      <default class="tip">
        <site pos="0 0.027 0" size="0.003" rgba="0.9 0.3 0.2 1" group="3"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="hand">
      <inertial pos="0 -0.005 0.045" mass="1.1485" diaginertia="0.0016 0.00083 0.0009"/>
      <geom name="palm" type="box" size="0.012 0.047 0.045" pos="0 -0.005 0.045"/>
      <geom name="thumb_mount" type="capsule" size="0.011" fromto="0.01 0.042 0.055 0.056 0.044 0.076"
            rgba="0.35 0.36 0.4 1"/>
      <geom name="wrist" type="cylinder" size="0.03 0.04" pos="0 -0.005 -0.04" contype="0"
            rgba="0.35 0.36 0.4 1"/>
      <site name="palm" pos="0.012 -0.005 0.045" size="0.004" group="3"/>
      <body name="thumb_base" pos="0.06217593 0.044372912 0.078734808" euler="0.225810 -1.083656 0.411355">
        <body name="thumb_knuckle">
          <inertial pos="0 0 0" mass="0.0176" diaginertia="5.7e-7 5.7e-7 5.7e-7"/>
          <joint class="abd" name="thumb_abd"/>
          <geom class="knuckle" name="thumb_knuckle"/>
          <body name="thumb_proximal" euler="1.5707963267948966 0 0">
            <inertial pos="0.0275 0 0" mass="0.0232" diaginertia="7.4e-7 6.2e-6 6.2e-6"/>
            <joint class="mcp" name="thumb_mcp"/>
            <geom class="proximal" name="thumb_proximal"/>
            <body name="thumb_medial" pos="0.055 0 0">
              <inertial pos="0.0125 0 0" mass="0.0158" diaginertia="5.1e-7 1.1e-6 1.1e-6"/>
              <joint class="pip" name="thumb_pip"/>
              <geom class="medial" name="thumb_medial"/>
              <body name="thumb_distal" pos="0.025 0 0" euler="0 0 -1.5707963267948966">
                <inertial pos="0.0007 0.0072 0" mass="0.0137" diaginertia="1.6e-6 4.4e-7 1.6e-6"/>
                <joint class="dip" name="thumb_dip"/>
                <geom class="distal" name="thumb_distal"/>
                <site class="tip" name="thumb_tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="index_base" pos="-0.002529881 0.03680013 0.107783545" euler="3.054326 -1.570796 0">
        <geom class="cover" name="index_cover"/>
        <body name="index_knuckle">
          <inertial pos="0 0 0" mass="0.0176" diaginertia="5.7e-7 5.7e-7 5.7e-7"/>
          <joint class="abd" name="index_abd"/>
          <geom class="knuckle" name="index_knuckle"/>
          <body name="index_proximal" euler="1.5707963267948966 0 0">
            <inertial pos="0.0275 0 0" mass="0.0232" diaginertia="7.4e-7 6.2e-6 6.2e-6"/>
            <joint class="mcp" name="index_mcp"/>
            <geom class="proximal" name="index_proximal"/>
            <body name="index_medial" pos="0.055 0 0">
              <inertial pos="0.0125 0 0" mass="0.0158" diaginertia="5.1e-7 1.1e-6 1.1e-6"/>
              <joint class="pip" name="index_pip"/>
              <geom class="medial" name="index_medial"/>
              <body name="index_distal" pos="0.025 0 0" euler="0 0 -1.5707963267948966">
                <inertial pos="0.0007 0.0072 0" mass="0.0137" diaginertia="1.6e-6 4.4e-7 1.6e-6"/>
                <joint class="dip" name="index_dip"/>
                <geom class="distal" name="index_distal"/>
                <site class="tip" name="index_tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="middle_base" pos="-0.0037 0.01 0.117783545" euler="-3.141593 -1.570796 0">
        <geom class="cover" name="middle_cover"/>
        <body name="middle_knuckle">
          <inertial pos="0 0 0" mass="0.0176" diaginertia="5.7e-7 5.7e-7 5.7e-7"/>
          <joint class="abd" name="middle_abd"/>
          <geom class="knuckle" name="middle_knuckle"/>
          <body name="middle_proximal" euler="1.5707963267948966 0 0">
            <inertial pos="0.0275 0 0" mass="0.0232" diaginertia="7.4e-7 6.2e-6 6.2e-6"/>
            <joint class="mcp" name="middle_mcp"/>
            <geom class="proximal" name="middle_proximal"/>
            <body name="middle_medial" pos="0.055 0 0">
              <inertial pos="0.0125 0 0" mass="0.0158" diaginertia="5.1e-7 1.1e-6 1.1e-6"/>
              <joint class="pip" name="middle_pip"/>
              <geom class="medial" name="middle_medial"/>
              <body name="middle_distal" pos="0.025 0 0" euler="0 0 -1.5707963267948966">
                <inertial pos="0.0007 0.0072 0" mass="0.0137" diaginertia="1.6e-6 4.4e-7 1.6e-6"/>
                <joint class="dip" name="middle_dip"/>
                <geom class="distal" name="middle_distal"/>
                <site class="tip" name="middle_tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="ring_base" pos="0 -0.01680013 0.11258354" euler="-3.054326 -1.570796 0">
        <geom class="cover" name="ring_cover"/>
        <body name="ring_knuckle">
          <inertial pos="0 0 0" mass="0.0176" diaginertia="5.7e-7 5.7e-7 5.7e-7"/>
          <joint class="abd" name="ring_abd"/>
          <geom class="knuckle" name="ring_knuckle"/>
          <body name="ring_proximal" euler="1.5707963267948966 0 0">
            <inertial pos="0.0275 0 0" mass="0.0232" diaginertia="7.4e-7 6.2e-6 6.2e-6"/>
            <joint class="mcp" name="ring_mcp"/>
            <geom class="proximal" name="ring_proximal"/>
            <body name="ring_medial" pos="0.055 0 0">
              <inertial pos="0.0125 0 0" mass="0.0158" diaginertia="5.1e-7 1.1e-6 1.1e-6"/>
              <joint class="pip" name="ring_pip"/>
              <geom class="medial" name="ring_medial"/>
              <body name="ring_distal" pos="0.025 0 0" euler="0 0 -1.5707963267948966">
                <inertial pos="0.0007 0.0072 0" mass="0.0137" diaginertia="1.6e-6 4.4e-7 1.6e-6"/>
                <joint class="dip" name="ring_dip"/>
                <geom class="distal" name="ring_distal"/>
                <site class="tip" name="ring_tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="little_base" pos="0.000971571 -0.0433963 0.093583545" euler="-2.967060 -1.570796 0">
        <geom class="cover" name="little_cover"/>
        <body name="little_knuckle">
          <inertial pos="0 0 0" mass="0.0176" diaginertia="5.7e-7 5.7e-7 5.7e-7"/>
          <joint class="abd" name="little_abd"/>
          <geom class="knuckle" name="little_knuckle"/>
          <body name="little_proximal" euler="1.5707963267948966 0 0">
            <inertial pos="0.0275 0 0" mass="0.0232" diaginertia="7.4e-7 6.2e-6 6.2e-6"/>
            <joint class="mcp" name="little_mcp"/>
            <geom class="proximal" name="little_proximal"/>
            <body name="little_medial" pos="0.055 0 0">
              <inertial pos="0.0125 0 0" mass="0.0158" diaginertia="5.1e-7 1.1e-6 1.1e-6"/>
              <joint class="pip" name="little_pip"/>
              <geom class="medial" name="little_medial"/>
              <body name="little_distal" pos="0.025 0 0" euler="0 0 -1.5707963267948966">
                <inertial pos="0.0007 0.0072 0" mass="0.0137" diaginertia="1.6e-6 4.4e-7 1.6e-6"/>
                <joint class="dip" name="little_dip"/>
                <geom class="distal" name="little_distal"/>
                <site class="tip" name="little_tip"/>
              </body>
            </body>
          </body>
        </body>
      </body>

    </body>
  </worldbody>

  <equality>
    <!-- DIP = PIP over the whole range (steel-wire coupling, exactly 1:1). -->
    <joint name="thumb_coupling" joint1="thumb_dip" joint2="thumb_pip" polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>
    <joint name="index_coupling" joint1="index_dip" joint2="index_pip" polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>
    <joint name="middle_coupling" joint1="middle_dip" joint2="middle_pip" polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>
    <joint name="ring_coupling" joint1="ring_dip" joint2="ring_pip" polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>
    <joint name="little_coupling" joint1="little_dip" joint2="little_pip" polycoef="0 1 0 0 0" solref="0.002 1" solimp="0.95 0.99 0.001"/>
  </equality>

  <actuator>
    <position class="abd" name="thumb_abd" joint="thumb_abd"/>
    <position class="mcp" name="thumb_mcp" joint="thumb_mcp"/>
    <position class="pip" name="thumb_pip" joint="thumb_pip"/>
    <position class="abd" name="index_abd" joint="index_abd"/>
    <position class="mcp" name="index_mcp" joint="index_mcp"/>
    <position class="pip" name="index_pip" joint="index_pip"/>
    <position class="abd" name="middle_abd" joint="middle_abd"/>
    <position class="mcp" name="middle_mcp" joint="middle_mcp"/>
    <position class="pip" name="middle_pip" joint="middle_pip"/>
    <position class="abd" name="ring_abd" joint="ring_abd"/>
    <position class="mcp" name="ring_mcp" joint="ring_mcp"/>
    <position class="pip" name="ring_pip" joint="ring_pip"/>
    <position class="abd" name="little_abd" joint="little_abd"/>
    <position class="mcp" name="little_mcp" joint="little_mcp"/>
    <position class="pip" name="little_pip" joint="little_pip"/>
  </actuator>
</mujoco>
