// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.

#include "mpc_ros2_control/rrbot_system.hpp"

#include <cmath>
#include <string>
#include <tuple>

#include "pluginlib/class_list_macros.hpp"
#include "rrbot_plant.hpp"

namespace mpc_ros2_control
{

using hardware_interface::CallbackReturn;
using hardware_interface::return_type;

CallbackReturn RrbotSystem::on_init(const hardware_interface::HardwareComponentInterfaceParams & params)
{
  if (SystemInterface::on_init(params) != CallbackReturn::SUCCESS) {
    return CallbackReturn::ERROR;
  }
  if (info_.joints.size() != 2) {
    RCLCPP_ERROR(get_logger(), "RrbotSystem simulates 2 joints; the URDF gives %zu", info_.joints.size());
    return CallbackReturn::ERROR;
  }
  for (std::size_t j = 0; j < 2; ++j) {
    const auto & joint = info_.joints[j];
    if (joint.command_interfaces.size() != 1 || joint.command_interfaces[0].name != "effort" ||
      joint.state_interfaces.size() != 2 || joint.state_interfaces[0].name != "position" ||
      joint.state_interfaces[1].name != "velocity")
    {
      RCLCPP_ERROR(
        get_logger(), "joint '%s': expected an effort command interface and position, velocity "
        "state interfaces, in that order", joint.name.c_str());
      return CallbackReturn::ERROR;
    }
    for (std::size_t s = 0; s < 2; ++s) {
      const std::string & initial = joint.state_interfaces[s].initial_value;
      x_[2 * j + s] = initial.empty() ? 0.0 : std::stod(initial);
    }
  }
  return CallbackReturn::SUCCESS;
}

CallbackReturn RrbotSystem::on_configure(const rclcpp_lifecycle::State &)
{
  // The handles the default export created, looked up once (by name is not real-time).
  for (std::size_t j = 0; j < 2; ++j) {
    const std::string & joint = info_.joints[j].name;
    states_[2 * j] = get_state_interface_handle(joint + "/position");
    states_[2 * j + 1] = get_state_interface_handle(joint + "/velocity");
    efforts_[j] = get_command_interface_handle(joint + "/effort");
  }
  for (std::size_t i = 0; i < 4; ++i) {
    std::ignore = set_state(states_[i], x_[i], true);
  }
  return CallbackReturn::SUCCESS;
}

return_type RrbotSystem::read(const rclcpp::Time &, const rclcpp::Duration &)
{
  for (std::size_t i = 0; i < 4; ++i) {
    std::ignore = set_state(states_[i], x_[i], false);
  }
  return return_type::OK;
}

return_type RrbotSystem::write(const rclcpp::Time &, const rclcpp::Duration & period)
{
  double u[2] = {0.0, 0.0};
  for (std::size_t j = 0; j < 2; ++j) {
    double effort = 0.0;
    if (get_command(efforts_[j], effort, false) && std::isfinite(effort)) {
      u[j] = effort;
    }
  }
  const double h = period.seconds();
  if (h > 0.0) {
    Rrbot::step(x_.data(), u, h);
  }
  return return_type::OK;
}

}  // namespace mpc_ros2_control

PLUGINLIB_EXPORT_CLASS(mpc_ros2_control::RrbotSystem, hardware_interface::SystemInterface)
