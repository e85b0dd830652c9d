// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.

#include "mpc_ros2_control/rrbot_system.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>

#include "mpc_capi.h"
#include "mpc_ros2_control/rrbot_plant.hpp"
#include "pluginlib/class_list_macros.hpp"

namespace mpc_ros2_control
{

using hardware_interface::CallbackReturn;
using hardware_interface::return_type;

RrbotSystem::~RrbotSystem() { mpc_plant_destroy(plant_); }

CallbackReturn RrbotSystem::on_init(const hardware_interface::HardwareComponentInterfaceParams & params)
{
  if (SystemInterface::on_init(params) != CallbackReturn::SUCCESS) {
    return CallbackReturn::ERROR;
  }
  const std::size_t n = info_.joints.size();
  for (const auto & joint : info_.joints) {
    if (joint.command_interfaces.size() != 1 || joint.command_interfaces[0].name != "effort" ||
      joint.state_interfaces.size() != 2 || joint.state_interfaces[0].name != "position" ||
      joint.state_interfaces[1].name != "velocity")
    {
      RCLCPP_ERROR(
        get_logger(), "joint '%s': expected an effort command interface and position, velocity "
        "state interfaces, in that order", joint.name.c_str());
      return CallbackReturn::ERROR;
    }
  }
  const auto urdf_path = info_.hardware_parameters.find("urdf_path");
  if (urdf_path != info_.hardware_parameters.end()) {
    if (!load_plant(urdf_path->second)) {
      return CallbackReturn::ERROR;
    }
  } else if (n != 2) {
    RCLCPP_ERROR(
      get_logger(), "RrbotSystem without a urdf_path parameter simulates the RRBot's 2 joints; the "
      "URDF gives %zu", n);
    return CallbackReturn::ERROR;
  }
  x_.assign(2 * n, 0.0);
  u_.assign(n, 0.0);
  states_.resize(2 * n);
  efforts_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    for (std::size_t s = 0; s < 2; ++s) {
      const std::string & initial = info_.joints[j].state_interfaces[s].initial_value;
      x_[2 * j + s] = initial.empty() ? 0.0 : std::stod(initial);
    }
  }
  return CallbackReturn::SUCCESS;
}

bool RrbotSystem::load_plant(const std::string & path)
{
  std::ifstream file(path);
  if (!file) {
    RCLCPP_ERROR(get_logger(), "urdf_path: cannot read '%s'", path.c_str());
    return false;
  }
  std::stringstream text;
  text << file.rdbuf();
  char err[1024] = {0};
  plant_ = mpc_plant_create(text.str().c_str(), err, sizeof err);
  if (plant_ == nullptr) {
    RCLCPP_ERROR(get_logger(), "urdf_path '%s': %s", path.c_str(), err);
    return false;
  }
  // The plant's joints are the URDF's movable joints in chain order: the <ros2_control> tag's
  // must be the same, in the same order, for the state to line up with the interfaces.
  const std::size_t n = mpc_plant_dof(plant_);
  bool same = n == info_.joints.size();
  char name[256];
  for (std::size_t j = 0; same && j < n; ++j) {
    same = mpc_plant_joint_name(plant_, j, name, sizeof name, nullptr) == MPC_STATUS_OK &&
      info_.joints[j].name == name;
  }
  if (!same) {
    RCLCPP_ERROR(
      get_logger(), "urdf_path '%s': its %zu movable joints (in chain order) are not the "
      "<ros2_control> tag's %zu joints in the same order", path.c_str(), n, info_.joints.size());
    return false;
  }
  RCLCPP_INFO(
    get_logger(), "simulating the URDF arm of '%s' (%zu joints) through the C ABI's plant",
    path.c_str(), n);
  return true;
}

CallbackReturn RrbotSystem::on_configure(const rclcpp_lifecycle::State &)
{
  // The handles the default export created, looked up once (by name is not real-time).
  for (std::size_t j = 0; j < efforts_.size(); ++j) {
    const std::string & joint = info_.joints[j].name;
    states_[2 * j] = get_state_interface_handle(joint + "/position");
    states_[2 * j + 1] = get_state_interface_handle(joint + "/velocity");
    efforts_[j] = get_command_interface_handle(joint + "/effort");
  }
  for (std::size_t i = 0; i < x_.size(); ++i) {
    std::ignore = set_state(states_[i], x_[i], true);
  }
  return CallbackReturn::SUCCESS;
}

return_type RrbotSystem::read(const rclcpp::Time &, const rclcpp::Duration &)
{
  for (std::size_t i = 0; i < x_.size(); ++i) {
    std::ignore = set_state(states_[i], x_[i], false);
  }
  return return_type::OK;
}

return_type RrbotSystem::write(const rclcpp::Time &, const rclcpp::Duration & period)
{
  for (std::size_t j = 0; j < u_.size(); ++j) {
    double effort = 0.0;
    u_[j] = get_command(efforts_[j], effort, false) && std::isfinite(effort) ? effort : 0.0;
  }
  const double h = period.seconds();
  if (h <= 0.0) {
    return return_type::OK;
  }
  if (plant_ == nullptr) {
    Rrbot::step(x_.data(), u_.data(), h);
    return return_type::OK;
  }
  // The state stays where it was when the dynamics fail (a non-finite state).
  return mpc_plant_step(plant_, x_.data(), x_.size(), u_.data(), u_.size(), h) == MPC_STATUS_OK ?
         return_type::OK : return_type::ERROR;
}

}  // namespace mpc_ros2_control

PLUGINLIB_EXPORT_CLASS(mpc_ros2_control::RrbotSystem, hardware_interface::SystemInterface)
