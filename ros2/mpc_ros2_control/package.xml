<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mpc_ros2_control</name>
  <version>0.1.0</version>
  <description>
    A linear MPC controller for ros2_control (chainable controller plugin
    mpc_ros2_control/MpcController). The controller itself is the Rust crate mpc-capi of the
    surrounding Cargo workspace, built with cargo by CMakeLists.txt and linked statically:
    a Rust toolchain (cargo) must be on PATH when building.
  </description>
  <maintainer email="maintainers@example.invalid">mpc-rs maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <!-- The Rust toolchain that builds the mpc-capi staticlib (rosdep key `cargo`, which brings
       rustc); the workspace's rust-version may need a newer one than the distribution's
       (rustup). -->
  <buildtool_depend>cargo</buildtool_depend>

  <depend>control_msgs</depend>
  <depend>controller_interface</depend>
  <depend>hardware_interface</depend>
  <depend>pluginlib</depend>
  <depend>rclcpp</depend>
  <depend>rclcpp_action</depend>
  <depend>rclcpp_lifecycle</depend>
  <depend>realtime_tools</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>controller_manager</exec_depend>

  <test_depend>action_msgs</test_depend>
  <test_depend>ament_cmake_gmock</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>controller_manager</test_depend>
  <test_depend>controller_manager_msgs</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>ros2_control_test_assets</test_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
