// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// mpc_ros2_control::RrbotSystem: a ros2_control hardware component that simulates the RRBot
// (rrbot/description/rrbot.urdf), so that a controller_manager closes a loop that moves:
// effort commands in, joint positions and velocities out, the plant integrated (RK4) over each
// write() period. The plant is the one the C ABI's C++ test uses (mpc-capi/tests/cpp/
// rrbot_plant.hpp): the RRBot only, not any URDF.

#ifndef MPC_ROS2_CONTROL__RRBOT_SYSTEM_HPP_
#define MPC_ROS2_CONTROL__RRBOT_SYSTEM_HPP_

#include <array>

#include "hardware_interface/system_interface.hpp"

namespace mpc_ros2_control
{

/// `mpc_ros2_control/RrbotSystem`: two joints (the URDF's `<ros2_control>` tag, in order), each
/// with an `effort` command interface and `position`, `velocity` state interfaces; a state's
/// `initial_value` param is where the simulation starts. read() publishes the state, write()
/// advances it under the commanded efforts (a NaN effort counts as zero: hardware starts with
/// NaN commands). Real-time: read() and write() allocate nothing and never wait.
class RrbotSystem : public hardware_interface::SystemInterface
{
public:
  hardware_interface::CallbackReturn on_init(
    const hardware_interface::HardwareComponentInterfaceParams & params) override;
  hardware_interface::CallbackReturn on_configure(
    const rclcpp_lifecycle::State & previous_state) override;
  hardware_interface::return_type read(
    const rclcpp::Time & time, const rclcpp::Duration & period) override;
  hardware_interface::return_type write(
    const rclcpp::Time & time, const rclcpp::Duration & period) override;

private:
  // x = [q1, q1dot, q2, q2dot], the plant's order; the handles in the same order.
  std::array<double, 4> x_{};
  std::array<hardware_interface::StateInterface::SharedPtr, 4> states_;
  std::array<hardware_interface::CommandInterface::SharedPtr, 2> efforts_;
};

}  // namespace mpc_ros2_control

#endif  // MPC_ROS2_CONTROL__RRBOT_SYSTEM_HPP_
