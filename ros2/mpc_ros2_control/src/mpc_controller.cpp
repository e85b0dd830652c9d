// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.

#include "mpc_ros2_control/mpc_controller.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "lifecycle_msgs/msg/state.hpp"
#include "pluginlib/class_list_macros.hpp"

#include "parameter_bridge.hpp"
#include "trajectory_server.hpp"

namespace mpc_ros2_control
{
namespace
{

using controller_interface::CallbackReturn;
using controller_interface::return_type;

constexpr std::size_t kErrLen = 1024;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The plugin's own parameters (not in the library's table): where the URDF comes from, the
// joint positions to linearise it at, how often to publish diagnostics, and how often the
// trajectory action publishes feedback and checks its goal's outcome (joint_trajectory_
// controller's name and default).
constexpr const char * kRobotDescription = "robot_description";
constexpr const char * kUrdfPath = "urdf_path";
constexpr const char * kLinearizeAt = "linearize_at";
constexpr const char * kDiagnosticsDecimation = "diagnostics_decimation";
constexpr const char * kActionMonitorRate = "action_monitor_rate";
constexpr double kDefaultActionMonitorRate = 20.0;  // Hz

// ~/reference keeps this many messages that the executor has not taken yet, reliably: a burst
// (a bad message and its correction sent back to back, a trajectory streamed faster than the
// executor runs) arrives whole instead of only its last message (the system default is depth 1).
constexpr std::size_t kReferenceQueueDepth = 100;

/// The names of one interface list, in the library's order.
std::vector<std::string> interface_names(MpcHandle * handle, MpcInterfaceKind kind)
{
  std::vector<std::string> names(mpc_interface_count(handle, kind));
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::size_t needed = 0;
    mpc_interface_name(handle, kind, i, nullptr, 0, &needed);
    std::vector<char> buf(needed > 0 ? needed : 1, '\0');
    mpc_interface_name(handle, kind, i, buf.data(), buf.size(), nullptr);
    names[i] = buf.data();
  }
  return names;
}

/// For each wanted name, the index of the loaned interface of that name (controller_manager
/// loans them in the configuration's order; matching by name does not rely on it).
template <typename Loaned>
bool match_interfaces(
  const std::vector<std::string> & wanted, const std::vector<Loaned> & loaned,
  std::vector<std::size_t> & index, std::string & missing)
{
  index.assign(wanted.size(), 0);
  for (std::size_t i = 0; i < wanted.size(); ++i) {
    bool found = false;
    for (std::size_t j = 0; j < loaned.size() && !found; ++j) {
      if (loaned[j].get_name() == wanted[i]) {
        index[i] = j;
        found = true;
      }
    }
    if (!found) {
      missing = wanted[i];
      return false;
    }
  }
  return true;
}

bool all_finite(const double * v, std::size_t n)
{
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) {
      return false;
    }
  }
  return true;
}

}  // namespace

MpcController::MpcController() = default;

MpcController::~MpcController()
{
  // The callbacks capture `this` and use the C handles: drop them first.
  parameter_callback_.reset();
  release_topics();
  mpc_reference_writer_free(reference_writer_);
  mpc_parameters_free(params_);
  mpc_destroy(handle_);
}

void MpcController::log_failure(
  const std::string & what, MpcStatus status, const char * message) const
{
  RCLCPP_ERROR(
    get_node()->get_logger(), "%s failed (MpcStatus %d): %s", what.c_str(),
    static_cast<int>(status), message);
}

// ------------------------------------------------------------------------------ on_init

CallbackReturn MpcController::on_init()
{
  std::array<char, kErrLen> err{};
  // Every parameter starts at the library's default; the node's values are pushed below.
  handle_ = mpc_create("{}", nullptr, err.data(), err.size());
  if (handle_ == nullptr) {
    RCLCPP_ERROR(get_node()->get_logger(), "mpc_create failed: %s", err.data());
    return CallbackReturn::ERROR;
  }
  params_ = mpc_parameters_new(handle_);
  reference_writer_ = mpc_reference_writer_new(handle_);
  try {
    if (!declare_parameters_from_table() || !push_node_parameters()) {
      return CallbackReturn::ERROR;
    }
    auto_declare<std::string>(kRobotDescription, "");
    auto_declare<std::string>(kUrdfPath, "");
    auto_declare<std::vector<double>>(kLinearizeAt, std::vector<double>());
    auto_declare<std::int64_t>(kDiagnosticsDecimation, 1);
    auto_declare<double>(kActionMonitorRate, kDefaultActionMonitorRate);
  } catch (const std::exception & e) {
    // e.g. rclcpp::exceptions::InvalidParameterTypeException: `dt: 1` for a double.
    RCLCPP_ERROR(get_node()->get_logger(), "declaring the parameters failed: %s", e.what());
    return CallbackReturn::ERROR;
  }
  parameter_callback_ = get_node()->add_on_set_parameters_callback(
    [this](const std::vector<rclcpp::Parameter> & parameters) {
      return on_parameters_set(parameters);
    });
  return CallbackReturn::SUCCESS;
}

bool MpcController::declare_parameters_from_table()
{
  auto node = get_node();
  for (std::size_t i = 0; i < mpc_param_count(); ++i) {
    TableEntry entry;
    std::string error;
    if (!describe_entry(params_, i, entry, error)) {
      RCLCPP_ERROR(node->get_logger(), "%s", error.c_str());
      return false;
    }
    table_names_.push_back(entry.name);
    if (node->has_parameter(entry.name)) {
      continue;
    }
    if (!entry.description.has_value) {
      // A required parameter: declared with its type only; the parameter file must set it
      // (configure names it otherwise).
      node->declare_parameter(
        entry.name, static_cast<rclcpp::ParameterType>(entry.description.ty), entry.descriptor);
      continue;
    }
    rclcpp::ParameterValue value;
    if (!table_value(params_, entry, value, error)) {
      RCLCPP_ERROR(node->get_logger(), "%s", error.c_str());
      return false;
    }
    node->declare_parameter(entry.name, value, entry.descriptor);
  }
  return true;
}

bool MpcController::push_node_parameters()
{
  auto node = get_node();
  // In the table's order, as a parameter file is read: Q_diag (nx) before state_lower (nx).
  for (std::size_t i = 0; i < mpc_param_count(); ++i) {
    TableEntry entry;
    std::string error;
    if (!describe_entry(params_, i, entry, error)) {
      RCLCPP_ERROR(node->get_logger(), "%s", error.c_str());
      return false;
    }
    rclcpp::Parameter parameter;
    if (!node->get_parameter(entry.name, parameter) ||
      parameter.get_type() == rclcpp::ParameterType::PARAMETER_NOT_SET)
    {
      continue;  // a required parameter the file does not set: configure reports it
    }
    if (set_table_value(params_, entry.name, parameter.get_parameter_value(), error) !=
      MPC_STATUS_OK)
    {
      RCLCPP_ERROR(node->get_logger(), "parameter '%s': %s", entry.name.c_str(), error.c_str());
      return false;
    }
  }
  return true;
}

rcl_interfaces::msg::SetParametersResult MpcController::on_parameters_set(
  const std::vector<rclcpp::Parameter> & parameters)
{
  rcl_interfaces::msg::SetParametersResult result;
  result.successful = true;
  // What the library held before this call, for the ones already passed on: a batch is all or
  // nothing in ROS, so a refusal later in it puts them back.
  std::vector<rclcpp::Parameter> applied;
  for (const auto & parameter : parameters) {
    const std::string & name = parameter.get_name();
    // Only the library's table goes through its setters; the plugin's own parameters and the
    // ones controller_manager declares (update_rate, ...) are left to ROS.
    if (std::find(table_names_.begin(), table_names_.end(), name) == table_names_.end()) {
      continue;
    }
    rclcpp::Parameter previous;
    const bool had_value = get_node()->get_parameter(name, previous);  // not committed yet
    std::string error;
    if (set_table_value(params_, name, parameter.get_parameter_value(), error) != MPC_STATUS_OK) {
      result.successful = false;
      result.reason = error;
      break;
    }
    if (had_value) {
      applied.push_back(previous);
    }
  }
  if (!result.successful) {
    for (auto it = applied.rbegin(); it != applied.rend(); ++it) {
      std::string ignored;
      set_table_value(params_, it->get_name(), it->get_parameter_value(), ignored);
    }
  }
  return result;
}

// ------------------------------------------------------------------------- configure

CallbackReturn MpcController::on_configure(const rclcpp_lifecycle::State &)
{
  std::array<char, kErrLen> err{};
  if (!load_model()) {
    return CallbackReturn::ERROR;
  }
  const unsigned int rate = get_update_rate();
  if (rate > 0) {
    const MpcStatus s = mpc_set_expected_period(handle_, 1.0 / rate, err.data(), err.size());
    if (s != MPC_STATUS_OK) {
      log_failure("mpc_set_expected_period", s, err.data());
      return CallbackReturn::ERROR;
    }
  }
  diagnostics_decimation_ = std::max<std::int64_t>(
    1, get_node()->get_parameter(kDiagnosticsDecimation).as_int());
  const double monitor_rate = get_node()->get_parameter(kActionMonitorRate).as_double();
  if (!(monitor_rate > 0.0 && std::isfinite(monitor_rate))) {
    RCLCPP_ERROR(
      get_node()->get_logger(), "%s is %g Hz; expected a finite rate > 0", kActionMonitorRate,
      monitor_rate);
    return CallbackReturn::ERROR;
  }
  const MpcStatus s = mpc_on_configure(handle_, err.data(), err.size());
  if (s != MPC_STATUS_OK) {
    log_failure("configure", s, err.data());
    return CallbackReturn::ERROR;
  }
  if (!read_layout()) {
    return CallbackReturn::ERROR;
  }
  create_topics();
  trajectory_server_ = std::make_unique<TrajectoryServer>(
    get_node(), handle_, get_node()->get_parameter("joints").as_string_array(), monitor_rate,
    [this] {
      return get_lifecycle_state().id() == lifecycle_msgs::msg::State::PRIMARY_STATE_ACTIVE;
    });
  RCLCPP_INFO(
    get_node()->get_logger(), "configured: nx = %zu, nu = %zu, N = %zu, %zu diagnostics values",
    nx_, command_names_.size(), horizon_, diagnostics_len_);
  return CallbackReturn::SUCCESS;
}

bool MpcController::load_model()
{
  auto node = get_node();
  std::string urdf = node->get_parameter(kRobotDescription).as_string();
  const std::string path = node->get_parameter(kUrdfPath).as_string();
  if (urdf.empty() && !path.empty()) {
    std::ifstream file(path);
    if (!file) {
      RCLCPP_ERROR(node->get_logger(), "urdf_path: cannot read '%s'", path.c_str());
      return false;
    }
    std::stringstream text;
    text << file.rdbuf();
    urdf = text.str();
  }
  if (urdf.empty()) {
    urdf = get_robot_description();  // what controller_manager received, if anything
  }
  const std::vector<double> q0 = node->get_parameter(kLinearizeAt).as_double_array();
  std::array<char, kErrLen> err{};
  // No URDF: the model is A_data/B_data (a null URDF also removes one given earlier).
  const MpcStatus s = mpc_set_model_urdf(
    handle_, urdf.empty() ? nullptr : urdf.c_str(), q0.empty() ? nullptr : q0.data(), q0.size(),
    err.data(), err.size());
  if (s != MPC_STATUS_OK) {
    log_failure("mpc_set_model_urdf", s, err.data());
    return false;
  }
  return true;
}

bool MpcController::read_layout()
{
  state_names_ = interface_names(handle_, MPC_INTERFACE_KIND_STATE);
  command_names_ = interface_names(handle_, MPC_INTERFACE_KIND_COMMAND);
  reference_names_ = interface_names(handle_, MPC_INTERFACE_KIND_REFERENCE);
  nx_ = state_names_.size();
  std::int64_t horizon = 0;
  if (mpc_param_get_integer(params_, "prediction_horizon", &horizon) != MPC_STATUS_OK ||
    horizon <= 0 || reference_names_.size() != nx_)
  {
    RCLCPP_ERROR(get_node()->get_logger(), "unexpected interface layout from the library");
    return false;
  }
  horizon_ = static_cast<std::size_t>(horizon);
  state_values_.assign(nx_, 0.0);
  command_values_.assign(command_names_.size(), 0.0);
  reference_interfaces_.assign(nx_, kNaN);
  diagnostics_len_ = mpc_diagnostics_len(handle_);
  return true;
}

void MpcController::create_topics()
{
  auto node = get_node();
  diagnostics_publisher_ =
    node->create_publisher<Float64MultiArray>("~/diagnostics", rclcpp::SystemDefaultsQoS());
  diagnostics_rt_ =
    std::make_unique<realtime_tools::RealtimePublisher<Float64MultiArray>>(diagnostics_publisher_);
  // Sized here so the real-time thread only copies into it.
  diagnostics_rt_->lock();
  diagnostics_rt_->msg_.layout.dim.resize(1);
  diagnostics_rt_->msg_.layout.dim[0].label = "mpc_diagnostics";  // fields: docs/diagnostics.md
  diagnostics_rt_->msg_.layout.dim[0].size = static_cast<std::uint32_t>(diagnostics_len_);
  diagnostics_rt_->msg_.layout.dim[0].stride = static_cast<std::uint32_t>(diagnostics_len_);
  diagnostics_rt_->msg_.data.assign(diagnostics_len_, 0.0);
  diagnostics_rt_->unlock();

  reference_subscription_ = node->create_subscription<Float64MultiArray>(
    "~/reference", rclcpp::QoS(rclcpp::KeepLast(kReferenceQueueDepth)).reliable(),
    [this](const std::shared_ptr<const Float64MultiArray> msg) {
      const std::size_t n = msg->data.size();
      // Checked here, off the real-time thread, so that it can log; the library checks again.
      if (n != nx_ && n != horizon_ * nx_) {
        RCLCPP_WARN(
          get_node()->get_logger(), "~/reference: %zu values dropped; expected %zu (a setpoint) "
          "or %zu (N x nx, step-major)", n, nx_, horizon_ * nx_);
        return;
      }
      if (!all_finite(msg->data.data(), n)) {
        RCLCPP_WARN(get_node()->get_logger(), "~/reference: a non-finite value; dropped");
        return;
      }
      const std::uint64_t refused = references_refused_rt_.load();
      if (refused != references_refused_logged_) {
        RCLCPP_WARN(
          get_node()->get_logger(), "~/reference: %llu reference(s) refused by the controller",
          static_cast<unsigned long long>(refused - references_refused_logged_));
        references_refused_logged_ = refused;
      }
      reference_buffer_.writeFromNonRT(ReferenceSlot{msg, ++reference_seq_received_});
    });
}

void MpcController::release_topics()
{
  trajectory_server_.reset();  // its writer before the handle
  reference_subscription_.reset();
  diagnostics_rt_.reset();
  diagnostics_publisher_.reset();
}

// ------------------------------------------------------------------------ interfaces

controller_interface::InterfaceConfiguration
MpcController::command_interface_configuration() const
{
  return {controller_interface::interface_configuration_type::INDIVIDUAL, command_names_};
}

controller_interface::InterfaceConfiguration
MpcController::state_interface_configuration() const
{
  return {controller_interface::interface_configuration_type::INDIVIDUAL, state_names_};
}

std::vector<hardware_interface::CommandInterface> MpcController::on_export_reference_interfaces()
{
  std::vector<hardware_interface::CommandInterface> interfaces;
  interfaces.reserve(reference_names_.size());
  for (std::size_t i = 0; i < reference_names_.size(); ++i) {
// Jazzy binds reference_interfaces_ storage through this (deprecated) constructor.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
    interfaces.emplace_back(get_node()->get_name(), reference_names_[i], &reference_interfaces_[i]);
#pragma GCC diagnostic pop
  }
  return interfaces;
}

bool MpcController::on_set_chained_mode(bool /*chained_mode*/)
{
  // Either mode is fine: in chained mode ~/reference is simply not read.
  return true;
}

// ------------------------------------------------------------------------ activation

CallbackReturn MpcController::on_activate(const rclcpp_lifecycle::State &)
{
  std::string missing;
  if (!match_interfaces(state_names_, state_interfaces_, state_index_, missing) ||
    !match_interfaces(command_names_, command_interfaces_, command_index_, missing))
  {
    RCLCPP_ERROR(get_node()->get_logger(), "interface '%s' was not assigned", missing.c_str());
    return CallbackReturn::ERROR;
  }
  read_state();
  for (std::size_t i = 0; i < command_values_.size(); ++i) {
    command_values_[i] = command_interfaces_[command_index_[i]].get_optional().value_or(kNaN);
  }
  // Hardware often starts with NaN commands: then u_{-1} = 0 (null means "all zero").
  const bool commands_known = all_finite(command_values_.data(), command_values_.size());
  std::array<char, kErrLen> err{};
  const MpcStatus s = mpc_on_activate(
    handle_, state_values_.data(), state_values_.size(),
    commands_known ? command_values_.data() : nullptr, commands_known ? command_values_.size() : 0,
    err.data(), err.size());
  if (s != MPC_STATUS_OK) {
    log_failure("activate", s, err.data());
    return CallbackReturn::ERROR;
  }
  // The measured state is the reference to hold, in chained mode too until upstream writes.
  reference_interfaces_ = state_values_;
  reference_seq_applied_ = reference_buffer_.readFromRT()->seq;  // older messages are stale
  cycle_ = 0;
  return CallbackReturn::SUCCESS;
}

CallbackReturn MpcController::on_deactivate(const rclcpp_lifecycle::State &)
{
  std::array<char, kErrLen> err{};
  // Why the last cycle failed, if it did (formatting is not real-time; here it may).
  if (mpc_last_update_error(handle_, err.data(), err.size()) == MPC_STATUS_OK && err[0] != '\0') {
    RCLCPP_WARN(get_node()->get_logger(), "last update error: %s", err.data());
  }
  const std::uint64_t write_failures = command_write_failures_.exchange(0);
  if (write_failures > 0) {
    RCLCPP_WARN(
      get_node()->get_logger(), "%llu command interface write(s) failed while active",
      static_cast<unsigned long long>(write_failures));
  }
  if (trajectory_server_ != nullptr) {
    trajectory_server_->abort_active_goal("Current goal cancelled during deactivate transition.");
  }
  return lifecycle_transition("deactivate", mpc_on_deactivate);
}

CallbackReturn MpcController::on_cleanup(const rclcpp_lifecycle::State &)
{
  release_topics();
  return lifecycle_transition("cleanup", mpc_on_cleanup);
}

CallbackReturn MpcController::on_error(const rclcpp_lifecycle::State &)
{
  release_topics();
  return lifecycle_transition("on_error", mpc_on_error);
}

CallbackReturn MpcController::on_shutdown(const rclcpp_lifecycle::State &)
{
  release_topics();
  return lifecycle_transition("shutdown", mpc_on_shutdown);
}

CallbackReturn MpcController::lifecycle_transition(
  const char * what, MpcStatus (*transition)(MpcHandle *, char *, std::size_t)) const
{
  std::array<char, kErrLen> err{};
  const MpcStatus s = transition(handle_, err.data(), err.size());
  if (s != MPC_STATUS_OK) {
    log_failure(what, s, err.data());
    return CallbackReturn::ERROR;
  }
  return CallbackReturn::SUCCESS;
}

// -------------------------------------------------------------------- real-time path
// No allocation, no log, no lock a non-real-time thread can hold for long (the realtime
// buffer and publisher only try_lock).

return_type MpcController::update_reference_from_subscribers(
  const rclcpp::Time &, const rclcpp::Duration &)
{
  const ReferenceSlot * slot = reference_buffer_.readFromRT();
  if (slot->msg == nullptr || slot->seq == reference_seq_applied_) {
    return return_type::OK;
  }
  reference_seq_applied_ = slot->seq;
  const std::vector<double> & r = slot->msg->data;
  if (mpc_reference_write(reference_writer_, r.data(), r.size(), nullptr, 0) != MPC_STATUS_OK) {
    references_refused_rt_.fetch_add(1, std::memory_order_relaxed);  // logged off this thread
    return return_type::OK;
  }
  // The exported interfaces show the first step, so a switch to chained mode starts from it.
  for (std::size_t i = 0; i < nx_ && i < r.size(); ++i) {
    reference_interfaces_[i] = r[i];
  }
  return return_type::OK;
}

return_type MpcController::update_and_write_commands(
  const rclcpp::Time & time, const rclcpp::Duration & period)
{
  if (is_in_chained_mode() && all_finite(reference_interfaces_.data(), nx_)) {
    // The upstream controller's setpoint, this cycle (a NaN one holds the previous).
    mpc_reference_write(reference_writer_, reference_interfaces_.data(), nx_, nullptr, 0);
  }
  read_state();
  const MpcStatus s = mpc_update(
    handle_, time.seconds(), period.seconds(), state_values_.data(), state_values_.size(),
    command_values_.data(), command_values_.size());
  if (s != MPC_STATUS_OK && s != MPC_STATUS_UPDATE_ERROR) {
    return return_type::ERROR;  // nothing usable written: leave the commands alone
  }
  // MPC_STATUS_UPDATE_ERROR wrote the fallback command: apply it, then report the error
  // (max_consecutive_failures reached, or a non-finite state value).
  write_commands();
  publish_diagnostics();
  return s == MPC_STATUS_OK ? return_type::OK : return_type::ERROR;
}

void MpcController::read_state()
{
  for (std::size_t i = 0; i < state_values_.size(); ++i) {
    // A failed read is NaN: the library then writes its fallback and reports an update error.
    state_values_[i] = state_interfaces_[state_index_[i]].get_optional().value_or(kNaN);
  }
}

void MpcController::write_commands()
{
  for (std::size_t i = 0; i < command_values_.size(); ++i) {
    if (!command_interfaces_[command_index_[i]].set_value(command_values_[i])) {
      command_write_failures_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

void MpcController::publish_diagnostics()
{
  if (diagnostics_rt_ == nullptr || (cycle_++ % diagnostics_decimation_) != 0) {
    return;
  }
  if (diagnostics_rt_->trylock()) {
    mpc_diagnostics_copy(handle_, diagnostics_rt_->msg_.data.data(), diagnostics_len_);
    diagnostics_rt_->unlockAndPublish();
  }
}

}  // namespace mpc_ros2_control

PLUGINLIB_EXPORT_CLASS(
  mpc_ros2_control::MpcController, controller_interface::ChainableControllerInterface)
