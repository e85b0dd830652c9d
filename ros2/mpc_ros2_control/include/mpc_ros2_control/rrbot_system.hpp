// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// mpc_ros2_control::RrbotSystem: a ros2_control hardware component that simulates an arm, so
// that a controller_manager closes a loop that moves: effort commands in, joint positions and
// velocities out, the plant integrated (RK4) over each write() period. The plant is the RRBot
// (rrbot/description/rrbot.urdf) written out by hand (rrbot_plant.hpp, this directory), or, with
// the hardware parameter `urdf_path`, any URDF arm's rigid-body dynamics through the C ABI's
// plant (mpc_plant_*).

#ifndef MPC_ROS2_CONTROL__RRBOT_SYSTEM_HPP_
#define MPC_ROS2_CONTROL__RRBOT_SYSTEM_HPP_

#include <string>
#include <vector>

#include "hardware_interface/system_interface.hpp"
#include "mpc_capi.h"

namespace mpc_ros2_control
{

/// `mpc_ros2_control/RrbotSystem`: the joints of the URDF's `<ros2_control>` tag, in order —
/// the RRBot's two, or with the hardware parameter `urdf_path` (a URDF file) that URDF's movable
/// joints in chain order (refused at init when they differ) — each with an `effort` command
/// interface and `position`, `velocity` state interfaces; a state's `initial_value` param is
/// where the simulation starts. read() publishes the state, write() advances it under the
/// commanded efforts (a NaN effort counts as zero: hardware starts with NaN commands; ERROR when
/// the URDF plant's dynamics fail). Real-time: read() and write() allocate nothing and never
/// wait.
class RrbotSystem : public hardware_interface::SystemInterface
{
public:
  ~RrbotSystem() override;
  hardware_interface::CallbackReturn on_init(
    const hardware_interface::HardwareComponentInterfaceParams & params) override;
  hardware_interface::CallbackReturn on_configure(
    const rclcpp_lifecycle::State & previous_state) override;
  hardware_interface::return_type read(
    const rclcpp::Time & time, const rclcpp::Duration & period) override;
  hardware_interface::return_type write(
    const rclcpp::Time & time, const rclcpp::Duration & period) override;

private:
  /// Makes `plant_` from the URDF file at `path`, checking its joints against the tag's.
  bool load_plant(const std::string & path);

  // x = [q1, q1dot, q2, q2dot, ...], the plant's order; the handles in the same order.
  std::vector<double> x_;
  std::vector<double> u_;
  std::vector<hardware_interface::StateInterface::SharedPtr> states_;
  std::vector<hardware_interface::CommandInterface::SharedPtr> efforts_;
  /// The URDF plant (`urdf_path`), or null: the hand-written RRBot.
  MpcPlant * plant_ = nullptr;
};

}  // namespace mpc_ros2_control

#endif  // MPC_ROS2_CONTROL__RRBOT_SYSTEM_HPP_
