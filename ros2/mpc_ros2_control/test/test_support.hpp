// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// What every test of this package sets up the same way: files read whole, a condition polled
// on the wall clock, and an executor spinning on a thread of its own (as controller_manager's
// executor does while its real-time thread updates).

#ifndef MPC_ROS2_CONTROL__TEST__TEST_SUPPORT_HPP_
#define MPC_ROS2_CONTROL__TEST__TEST_SUPPORT_HPP_

#include <chrono>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "rclcpp/rclcpp.hpp"

namespace mpc_test
{

/// The whole file at `path` ("" when it cannot be read).
inline std::string read_file(const std::string & path)
{
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

/// Polls `done()` every millisecond of wall time for up to `timeout`; true when done.
template<typename Done>
bool wait_for(Done done, std::chrono::milliseconds timeout = std::chrono::seconds(5))
{
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

/// A single-threaded executor that spins on a thread of its own from start() until it is
/// stopped (stop(), or its destruction): cancelled, then joined.
class Spinner
{
public:
  Spinner()
  : executor_(std::make_shared<rclcpp::executors::SingleThreadedExecutor>()) {}
  ~Spinner() {stop();}

  Spinner(const Spinner &) = delete;
  Spinner & operator=(const Spinner &) = delete;

  /// The executor (to add nodes to, or to hand to a controller_manager).
  const std::shared_ptr<rclcpp::executors::SingleThreadedExecutor> & executor() const
  {
    return executor_;
  }

  /// Starts spinning on the spinner's thread.
  void start() {thread_ = std::thread([this] {executor_->spin();});}

  /// Cancels the spin and waits for the thread (a no-op when not spinning).
  void stop()
  {
    executor_->cancel();
    if (thread_.joinable()) {
      thread_.join();
    }
  }

private:
  std::shared_ptr<rclcpp::executors::SingleThreadedExecutor> executor_;
  std::thread thread_;
};

}  // namespace mpc_test

#endif  // MPC_ROS2_CONTROL__TEST__TEST_SUPPORT_HPP_
