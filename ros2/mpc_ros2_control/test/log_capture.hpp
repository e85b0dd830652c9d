// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// Captures what the process logs through rcutils (RCLCPP_ERROR & co.), so that a test can
// check that a refusal was logged with the library's message. The lines are still printed.

#ifndef MPC_ROS2_CONTROL__TEST__LOG_CAPTURE_HPP_
#define MPC_ROS2_CONTROL__TEST__LOG_CAPTURE_HPP_

#include <string>
#include <vector>

namespace mpc_test
{

/// Installs the capturing output handler (after rclcpp::init, which installs its own); the
/// previous handler keeps printing.
void capture_logs();

/// The messages logged since the last clear_logs(), formatted, oldest first.
std::vector<std::string> logged();

void clear_logs();

/// Whether a logged message contains `text`.
bool logged_containing(const std::string & text);

}  // namespace mpc_test

#endif  // MPC_ROS2_CONTROL__TEST__LOG_CAPTURE_HPP_
