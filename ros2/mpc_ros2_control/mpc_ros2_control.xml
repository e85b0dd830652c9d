<library path="mpc_ros2_control">
  <class name="mpc_ros2_control/MpcController"
         type="mpc_ros2_control::MpcController"
         base_class_type="controller_interface::ChainableControllerInterface">
    <description>
      Linear MPC (condensed QP, allocation-free update) for joints with position and velocity
      state interfaces and effort command interfaces; exports position/velocity reference
      interfaces for chaining. The controller is the Rust crate mpc-capi behind its C ABI.
    </description>
  </class>
</library>
