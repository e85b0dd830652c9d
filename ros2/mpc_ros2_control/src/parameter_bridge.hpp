// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// Conversions between the C ABI's parameter table (mpc_param_*) and rclcpp parameter values.
// Not real time: these run in on_init and in the parameter callback.

#ifndef MPC_ROS2_CONTROL__PARAMETER_BRIDGE_HPP_
#define MPC_ROS2_CONTROL__PARAMETER_BRIDGE_HPP_

#include <cstddef>
#include <string>

#include "rcl_interfaces/msg/parameter_descriptor.hpp"
#include "rclcpp/parameter_value.hpp"

#include "mpc_capi.h"

namespace mpc_ros2_control
{

/// One row of the library's parameter table, as ROS wants it.
struct TableEntry
{
  std::string name;
  MpcParamDescription description{};
  /// rcl_interfaces/ParameterDescriptor: name, type, description, read_only = !live.
  rcl_interfaces::msg::ParameterDescriptor descriptor;
};

/// Row `index` of the table (0 <= index < mpc_param_count()); false with `error` set otherwise.
bool describe_entry(
  const MpcParameters * params, std::size_t index, TableEntry & entry, std::string & error);

/// The library's current value of `entry` (it must have one: entry.description.has_value).
bool table_value(
  const MpcParameters * params, const TableEntry & entry, rclcpp::ParameterValue & value,
  std::string & error);

/// Passes `value` through the library's validated setter for `name`. MPC_STATUS_OK, or the
/// status with the library's message in `error` (a refused change left nothing changed).
MpcStatus set_table_value(
  const MpcParameters * params, const std::string & name, const rclcpp::ParameterValue & value,
  std::string & error);

}  // namespace mpc_ros2_control

#endif  // MPC_ROS2_CONTROL__PARAMETER_BRIDGE_HPP_
