<library path="mpc_ros2_control_rrbot_system">
  <class name="mpc_ros2_control/RrbotSystem"
         type="mpc_ros2_control::RrbotSystem"
         base_class_type="hardware_interface::SystemInterface">
    <description>
      The RRBot (rrbot/description/rrbot.urdf), or any URDF arm (hardware parameter urdf_path),
      simulated: effort commands integrated into joint positions and velocities (RK4 over each
      write period), for closing a controller_manager loop without a simulator.
    </description>
  </class>
</library>
