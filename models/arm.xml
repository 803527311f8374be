<!-- Planar industrial arm (PA10-like link lengths) whose hand works in the x-z plane.
     All joints are hinges about +y; an angle q turns +z toward +x. At q = 0 every link
     points straight up. vrl::physics::ArmWorld drives the joints through qfrc_applied,
     overrides the timestep and reads the link lengths from this file, so keep the layout:
     base -> upper_arm(shoulder) -> forearm(elbow) -> hand(wrist), hand site on the wrist axis. -->
<mujoco model="vrl_arm">
  <compiler angle="radian"/>
  <!-- contacts are off: the arm moves in free space and nothing may touch -->
  <option timestep="0.001" gravity="0 0 -9.81" integrator="Euler">
    <flag contact="disable"/>
  </option>
  <default>
    <joint type="hinge" axis="0 1 0" damping="0" armature="0"/>
    <geom contype="0" conaffinity="0" rgba="0.8 0.8 0.75 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="1.5 1.5 0.05" rgba="0.3 0.3 0.3 1"/>
    <!-- fixed column; the shoulder axis sits 0.8 m above the floor, 0.65 m behind x = 0 -->
    <body name="base" pos="-0.65 0 0.8">
      <geom type="cylinder" fromto="0 0 -0.8 0 0 0" size="0.08"/>
      <body name="upper_arm">
        <!-- armature: rotor inertia reflected through the gear (harmonic drive, ratio ~100) -->
        <joint name="shoulder" armature="1.0"/>
        <!-- 0.45 m link, 6 kg, rod-like inertia m*L^2/12 -->
        <inertial pos="0 0 0.225" mass="6.0" diaginertia="0.10 0.10 0.01"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.45" size="0.05"/>
        <body name="forearm" pos="0 0 0.45">
          <joint name="elbow" armature="0.5"/>
          <!-- 0.48 m link, 3.5 kg -->
          <inertial pos="0 0 0.24" mass="3.5" diaginertia="0.067 0.067 0.004"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.48" size="0.04"/>
          <body name="hand" pos="0 0 0.48">
            <!-- the wrist keeps the hand level; the hand site lies on its axis -->
            <joint name="wrist" armature="0.2"/>
            <inertial pos="0 0 0" mass="1.0" diaginertia="0.003 0.003 0.003"/>
            <geom type="box" size="0.05 0.05 0.03"/>
            <site name="hand" size="0.01"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
