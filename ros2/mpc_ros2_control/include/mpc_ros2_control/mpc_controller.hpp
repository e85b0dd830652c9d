// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// mpc_ros2_control::MpcController: a chainable ros2_control controller whose every callback is
// forwarded to the Rust MPC controller through its C ABI (mpc-capi/include/mpc_capi.h). The
// plugin owns the ROS side only: parameters declared from the library's table, interfaces,
// the ~/reference subscription (through a realtime buffer), the ~/diagnostics publisher
// (through a realtime publisher), the exported reference interfaces for chaining, and the
// ~/joint_trajectory topic and ~/follow_joint_trajectory action (src/trajectory_server.hpp,
// through the library's wait-free trajectory writer). The
// numerics, validation and the allocation-free update live in the library.

#ifndef MPC_ROS2_CONTROL__MPC_CONTROLLER_HPP_
#define MPC_ROS2_CONTROL__MPC_CONTROLLER_HPP_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "controller_interface/chainable_controller_interface.hpp"
#include "rclcpp/rclcpp.hpp"
#include "rclcpp_lifecycle/state.hpp"
#include "realtime_tools/realtime_buffer.hpp"
#include "realtime_tools/realtime_publisher.hpp"
#include "std_msgs/msg/float64_multi_array.hpp"

#include "mpc_capi.h"

namespace mpc_ros2_control
{

class TrajectoryServer;

/// The MPC controller as a ros2_control plugin (`mpc_ros2_control/MpcController`).
///
/// Claims `<joint>/effort` command interfaces, reads `<joint>/position` and `<joint>/velocity`
/// state interfaces (the names and order come from `mpc_interface_name`), and exports
/// `<controller>/<joint>/position`, `<controller>/<joint>/velocity` reference interfaces: in
/// chained mode they are the setpoint, written to the library each cycle.
class MpcController : public controller_interface::ChainableControllerInterface
{
public:
  MpcController();
  ~MpcController() override;

  MpcController(const MpcController &) = delete;
  MpcController & operator=(const MpcController &) = delete;

  controller_interface::CallbackReturn on_init() override;
  controller_interface::InterfaceConfiguration command_interface_configuration() const override;
  controller_interface::InterfaceConfiguration state_interface_configuration() const override;

  controller_interface::CallbackReturn on_configure(
    const rclcpp_lifecycle::State & previous_state) override;
  controller_interface::CallbackReturn on_activate(
    const rclcpp_lifecycle::State & previous_state) override;
  controller_interface::CallbackReturn on_deactivate(
    const rclcpp_lifecycle::State & previous_state) override;
  controller_interface::CallbackReturn on_cleanup(
    const rclcpp_lifecycle::State & previous_state) override;
  controller_interface::CallbackReturn on_error(
    const rclcpp_lifecycle::State & previous_state) override;
  controller_interface::CallbackReturn on_shutdown(
    const rclcpp_lifecycle::State & previous_state) override;

protected:
  std::vector<hardware_interface::CommandInterface> on_export_reference_interfaces() override;
  bool on_set_chained_mode(bool chained_mode) override;
  controller_interface::return_type update_reference_from_subscribers(
    const rclcpp::Time & time, const rclcpp::Duration & period) override;
  controller_interface::return_type update_and_write_commands(
    const rclcpp::Time & time, const rclcpp::Duration & period) override;

private:
  using Float64MultiArray = std_msgs::msg::Float64MultiArray;

  /// A received reference and its sequence number: the real-time side compares numbers, so it
  /// never has to keep (and later free) a message of its own.
  struct ReferenceSlot
  {
    std::shared_ptr<const Float64MultiArray> msg;
    std::uint64_t seq = 0;
  };

  // on_init
  bool declare_parameters_from_table();
  bool push_node_parameters();
  rcl_interfaces::msg::SetParametersResult on_parameters_set(
    const std::vector<rclcpp::Parameter> & parameters);

  // on_configure
  bool load_model();
  bool read_layout();
  void create_topics();
  void release_topics();

  // update
  void read_state();
  void write_commands();
  void publish_diagnostics();

  /// "`what`: the library's message" as a log line, at error level.
  void log_failure(const std::string & what, MpcStatus status, const char * message) const;

  /// Runs one of the library's lifecycle transitions (`mpc_on_deactivate`, `mpc_on_cleanup`,
  /// ...): SUCCESS, or the failure logged under `what` and ERROR.
  controller_interface::CallbackReturn lifecycle_transition(
    const char * what, MpcStatus (*transition)(MpcHandle *, char *, std::size_t)) const;

  MpcHandle * handle_ = nullptr;
  MpcParameters * params_ = nullptr;
  MpcReferenceWriter * reference_writer_ = nullptr;

  // The names in the library's parameter table (the ones the parameter callback forwards).
  std::vector<std::string> table_names_;

  // The interface lists in the library's order (full names, e.g. "joint1/position").
  std::vector<std::string> state_names_;
  std::vector<std::string> command_names_;
  std::vector<std::string> reference_names_;
  // state_interfaces_[state_index_[i]] is state_names_[i]; likewise for commands.
  std::vector<std::size_t> state_index_;
  std::vector<std::size_t> command_index_;

  // Buffers the real-time path uses, sized at configure.
  std::vector<double> state_values_;
  std::vector<double> command_values_;
  std::size_t nx_ = 0;
  std::size_t horizon_ = 0;
  std::size_t diagnostics_len_ = 0;
  std::int64_t diagnostics_decimation_ = 1;
  std::int64_t cycle_ = 0;

  rclcpp::node_interfaces::OnSetParametersCallbackHandle::SharedPtr parameter_callback_;

  rclcpp::Subscription<Float64MultiArray>::SharedPtr reference_subscription_;
  realtime_tools::RealtimeBuffer<ReferenceSlot> reference_buffer_;
  std::uint64_t reference_seq_received_ = 0;  // executor thread
  std::uint64_t reference_seq_applied_ = 0;   // real-time thread
  std::atomic<std::uint64_t> references_refused_rt_{0};
  std::uint64_t references_refused_logged_ = 0;

  rclcpp::Publisher<Float64MultiArray>::SharedPtr diagnostics_publisher_;
  std::unique_ptr<realtime_tools::RealtimePublisher<Float64MultiArray>> diagnostics_rt_;

  std::atomic<std::uint64_t> command_write_failures_{0};

  // ~/joint_trajectory and ~/follow_joint_trajectory, from configure to cleanup.
  std::unique_ptr<TrajectoryServer> trajectory_server_;
};

}  // namespace mpc_ros2_control

#endif  // MPC_ROS2_CONTROL__MPC_CONTROLLER_HPP_
