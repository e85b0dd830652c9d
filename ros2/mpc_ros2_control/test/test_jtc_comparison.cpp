// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// The same planned trajectory followed on the simulated RRBot (mpc_ros2_control/RrbotSystem,
// effort interfaces) inside a controller_manager at 1 kHz by this package's MPC and by
// ros2_controllers' joint_trajectory_controller (JTC: effort command interface, its PID), the
// latter without and with the URDF's gravity g(q_d) as feed-forward — the trajectory's effort,
// which JTC adds to its PID output. All on the same torque limits: the URDF's effort limit,
// enforced by the controller_manager (enforce_command_limits) on whatever a controller commands,
// and the MPC's input bounds. Each gets one FollowJointTrajectory goal from an rclcpp_action
// client; per cycle the test records the measured state and the efforts the controller asked
// for (before the limit), then reports tracking RMS and peak error against the planned
// trajectory, the final error, RMS effort, cycles over the limit and the controller's update()
// time (median, p99).
//
// The MPC runs as shipped, with the effort weighed 100x less, with `input_reference: model`
// (R weighs the effort around the model's feed-forward along the trajectory), and with that
// and the effort's rate weighed 100x less.
// Asserted: every goal ends SUCCESSFUL, every run tracks (RMS under kTrackingRms), nothing
// asks for more than the limit. Which controller tracks closer is measured, not asserted
// (docs/benchmarks.md).
// MPC_JTC_REPORT=<file> appends the table and the machine's load average.

#include <gmock/gmock.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "cm_loop.hpp"
#include "control_msgs/action/follow_joint_trajectory.hpp"
#include "joint_trajectory_controller/joint_trajectory_controller.hpp"
#include "mpc_ros2_control/mpc_controller.hpp"
#include "mpc_ros2_control/rrbot_plant.hpp"
#include "rclcpp/rclcpp.hpp"
#include "rclcpp_action/rclcpp_action.hpp"

namespace
{

using FollowJointTrajectory = control_msgs::action::FollowJointTrajectory;
using GoalHandle = rclcpp_action::ClientGoalHandle<FollowJointTrajectory>;
using controller_interface::return_type;

constexpr double kPeriod = 0.001;     // s, the controller_manager's update period
constexpr double kHold = 2.0;         // s held at the start before the goal
constexpr double kDuration = 4.0;     // s, the trajectory
constexpr double kSettle = 0.5;       // s after its end, measured too
constexpr double kSpacing = 0.02;     // s between the trajectory's points (a planner's sampling)
constexpr double kEffortLimit = 3.0;  // N m, the URDF's <limit effort="3">
constexpr double kBandwidthHz = 10.0; // the PID gains' closed-loop bandwidth (see jtc_yaml)
constexpr double kTrackingRms = 0.002;  // rad: "tracks"
constexpr int kMaxCycles = 20000;
const std::array<double, 2> kStart = {0.0, 0.0};  // upright: at rest without effort
const std::array<double, 2> kAmplitude = {0.06, -0.05}; // rad

/// The planned motion: q_d = q0 + A s(t), s = ((1 - cos ωt) / 2)², two strokes out and back,
/// at rest (velocity and acceleration 0) at both ends. Writes q, q̇, q̈ of joint `j` at `t`.
void planned(double t, std::size_t j, double & q, double & v, double & a)
{
  const double w = 4.0 * M_PI / kDuration;
  const double tc = std::clamp(t, 0.0, kDuration);
  const double c = std::cos(w * tc), s = std::sin(w * tc), u = (1.0 - c) / 2.0;
  q = kStart[j] + kAmplitude[j] * u * u;
  v = kAmplitude[j] * u * w * s;
  a = kAmplitude[j] * 0.5 * w * w * (s * s + (1.0 - c) * c);
}

/// The goal: the motion sampled every kSpacing (positions, velocities, accelerations, exactly
/// at rest at the end); with `gravity`, each point's effort is the URDF's g(q_d).
FollowJointTrajectory::Goal goal(bool gravity)
{
  FollowJointTrajectory::Goal g;
  g.trajectory.joint_names = {"joint1", "joint2"};
  const int n = static_cast<int>(std::lround(kDuration / kSpacing));
  for (int i = 1; i <= n; ++i) {
    trajectory_msgs::msg::JointTrajectoryPoint p;
    const double t = i * kSpacing;
    p.positions.resize(2);
    p.velocities.resize(2);
    p.accelerations.resize(2);
    for (std::size_t j = 0; j < 2; ++j) {
      planned(t, j, p.positions[j], p.velocities[j], p.accelerations[j]);
      if (i == n) {
        p.velocities[j] = 0.0;
        p.accelerations[j] = 0.0;
      }
    }
    if (gravity) {
      p.effort.resize(2);
      Rrbot::gravity(p.positions[0], p.positions[1], p.effort.data());
    }
    p.time_from_start = rclcpp::Duration::from_seconds(t);
    g.trajectory.points.push_back(p);
  }
  return g;
}

/// What a controller saw and asked for, cycle by cycle (storage reserved up front).
class Log
{
public:
  Log()
  {
    t.reserve(kMaxCycles);
    q.reserve(2 * kMaxCycles);
    u.reserve(2 * kMaxCycles);
    update_ns.reserve(kMaxCycles);
  }

  /// Appends the cycle at `time`: positions and commanded efforts by interface name.
  template<typename States, typename Commands>
  void record(const rclcpp::Time & time, const States & states, const Commands & commands, long ns)
  {
    if (t.size() >= kMaxCycles) {
      return;
    }
    t.push_back(time.seconds());
    for (const char * joint : {"joint1", "joint2"}) {
      q.push_back(value(states, std::string(joint) + "/position"));
      u.push_back(value(commands, std::string(joint) + "/effort"));
    }
    update_ns.push_back(ns);
  }

  std::vector<double> t, q, u;
  std::vector<long> update_ns;

private:
  template<typename Interfaces>
  static double value(const Interfaces & interfaces, const std::string & name)
  {
    for (const auto & i : interfaces) {
      if (i.get_name() == name) {
        return i.get_optional().value_or(NAN);
      }
    }
    return NAN;
  }
};

using Clock = std::chrono::steady_clock;
long since(Clock::time_point t0)
{
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
}

/// joint_trajectory_controller, recording each cycle after its update().
class RecordedJtc : public joint_trajectory_controller::JointTrajectoryController
{
public:
  return_type update(const rclcpp::Time & time, const rclcpp::Duration & period) override
  {
    const auto t0 = Clock::now();
    const auto r = JointTrajectoryController::update(time, period);
    log.record(time, state_interfaces_, command_interfaces_, since(t0));
    return r;
  }
  Log log;
};

/// The MPC plugin's controller, recording each cycle after its update.
class RecordedMpc : public mpc_ros2_control::MpcController
{
public:
  Log log;

protected:
  return_type update_and_write_commands(
    const rclcpp::Time & time, const rclcpp::Duration & period) override
  {
    const auto t0 = Clock::now();
    const auto r = MpcController::update_and_write_commands(time, period);
    log.record(time, state_interfaces_, command_interfaces_, since(t0));
    return r;
  }
};

/// The controllers' parameter file: the MPC's (config/rrbot_controllers.yaml) with the command
/// limits enforced, and JTC's. JTC's documentation gives its control law, not gains; these
/// are the rule mpc-sim's in-process JTC baseline uses (mpc_sim::trajectory::baseline::pid_gains):
/// each joint's closed loop with inertia m_j = M_jj(q0) at a triple pole -ω, ω = 2π·10 Hz
/// (k_p = 3 m ω², k_i = m ω³, k_d = 3 m ω), the integral and the PID's output clamped at the
/// effort limit.
std::string parameter_file()
{
  std::string text = cm_loop::read_file(MPC_RRBOT_CONTROLLERS_YAML);
  const std::string rate = "update_rate: 1000";
  const auto at = text.find(rate);
  EXPECT_NE(at, std::string::npos) << "rrbot_controllers.yaml's update_rate";
  // The loop's simulated time for every controller (see cm_loop::Loop), and the URDF's limits.
  text.insert(at + rate.size(), "\n    use_sim_time: true\n    enforce_command_limits: true");
  // The same MPC with the effort weighed 100x less (the section repeated under another
  // controller name, the changed key after it: the last of a key counts).
  const std::string section = "mpc_controller:\n  ros__parameters:\n";
  const auto mpc = text.find(section);
  EXPECT_NE(mpc, std::string::npos) << "rrbot_controllers.yaml's mpc_controller section";
  const std::string shipped = text.substr(mpc + section.size());
  text += "\nmpc_low_r:\n  ros__parameters:\n" + shipped + "\n    R_diag: [0.0005, 0.0005]\n";
  // The same MPC with R weighing the effort around the model's feed-forward along the
  // trajectory (input_reference: model) instead of around zero.
  text += "\nmpc_model_ff:\n  ros__parameters:\n" + shipped + "\n    input_reference: model\n";
  // ... and the effort's rate weighed 100x less: the first move's weight is S·dt/T, 10 S at
  // 1 kHz, which brakes the command following the feed-forward's change from cycle to cycle.
  text += "\nmpc_model_ff_low_s:\n  ros__parameters:\n" + shipped +
    "\n    input_reference: model\n    S_diag: [0.01, 0.01]\n";
  double mass[3];
  Rrbot::mass_matrix(kStart[1], mass);
  const double w = 2.0 * M_PI * kBandwidthHz;
  text += "\njtc:\n  ros__parameters:\n    joints: [joint1, joint2]\n"
    "    command_interfaces: [effort]\n    state_interfaces: [position, velocity]\n    gains:\n";
  const std::array<double, 2> m = {mass[0], mass[2]};
  for (std::size_t j = 0; j < 2; ++j) {
    char line[512];
    std::snprintf(
      line, sizeof line,
      "      joint%zu: {p: %.3f, i: %.3f, d: %.3f, i_clamp_max: %.1f, i_clamp_min: %.1f, "
      "u_clamp_max: %.1f, u_clamp_min: %.1f}\n",
      j + 1, 3.0 * m[j] * w * w, m[j] * w * w * w, 3.0 * m[j] * w, kEffortLimit, -kEffortLimit,
      kEffortLimit, -kEffortLimit);
    text += line;
  }
  const auto path = std::filesystem::temp_directory_path() /
    ("jtc_comparison_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

/// One run's figures.
struct Figures
{
  std::string name;
  int8_t error_code = -1;
  int cycles = 0;
  double rms = 0, peak = 0, final_error = 0, rms_effort = 0, max_effort = 0;
  int over_limit = 0;
  double median_us = 0, p99_us = 0;
};

/// The figures of `log` from the trajectory's start `t0` to kSettle after its end.
Figures figures(const std::string & name, const Log & log, double t0)
{
  Figures f;
  f.name = name;
  double se = 0, su = 0;
  std::array<double, 2> last = {0.0, 0.0};
  std::vector<long> ns;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    const double t = log.t[k] - t0;
    if (t < 0.0 || t > kDuration + kSettle) {
      continue;
    }
    for (std::size_t j = 0; j < 2; ++j) {
      double q, v, a;
      planned(t, j, q, v, a);
      const double e = log.q[2 * k + j] - q, u = log.u[2 * k + j];
      se += e * e;
      f.peak = std::max(f.peak, std::abs(e));
      last[j] = std::abs(e);
      const double applied = std::clamp(std::isfinite(u) ? u : 0.0, -kEffortLimit, kEffortLimit);
      su += applied * applied;
      f.max_effort = std::max(f.max_effort, std::abs(u));
      f.over_limit += std::abs(u) > kEffortLimit + 1e-9 ? 1 : 0;
    }
    ns.push_back(log.update_ns[k]);
    ++f.cycles;
  }
  if (f.cycles == 0) {
    return f;
  }
  f.final_error = std::max(last[0], last[1]);
  f.rms = std::sqrt(se / (2.0 * f.cycles));
  f.rms_effort = std::sqrt(su / (2.0 * f.cycles));
  std::sort(ns.begin(), ns.end());
  f.median_us = ns[ns.size() / 2] / 1e3;
  f.p99_us = ns[std::min(ns.size() - 1, ns.size() * 99 / 100)] / 1e3;
  return f;
}

/// The simulated RRBot started upright, the equilibrium that needs no effort: the arm stays
/// there, exactly, however many cycles pass before a controller is active, so every run
/// starts from the same state.
std::string upright()
{
  return cm_loop::rrbot_simulated(false, kStart[0], kStart[1]);
}

/// Runs `controller` (made by the test, added as `type` under `name`) on a fresh
/// controller_manager over the simulated RRBot: held kHold, then `g` sent; cycles until the
/// result and kSettle past the trajectory's end. The figures from its log.
template<typename Controller>
Figures run(
  const std::string & label, const std::shared_ptr<Controller> & controller,
  const std::string & name, const std::string & type, const FollowJointTrajectory::Goal & g,
  const std::string & params)
{
  auto client_node = std::make_shared<rclcpp::Node>("jtc_comparison_client");
  auto client = rclcpp_action::create_client<FollowJointTrajectory>(
    client_node, "/" + name + "/follow_joint_trajectory");
  cm_loop::Loop loop(upright(), params, kPeriod, 1.0);
  loop.add_node(client_node);
  loop.start(controller, name, type);
  EXPECT_TRUE(cm_loop::wait_for([&] {return client->action_server_is_ready();}));
  loop.run(static_cast<int>(kHold / kPeriod));

  // Accepted without a cycle (both take the goal on the executor); it starts at the next update.
  Figures f;
  f.name = label;
  auto sent = client->async_send_goal(g);
  if (sent.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    ADD_FAILURE() << label << ": no goal response";
    return f;
  }
  auto handle = sent.get();
  if (handle == nullptr) {
    ADD_FAILURE() << label << ": goal rejected";
    return f;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the accepted callback ran
  const double t0 = loop.now().seconds();
  auto result = client->async_get_result(handle);
  const int cycles = static_cast<int>((kDuration + kSettle) / kPeriod) + 1;
  for (int k = 0; k < kMaxCycles / 2; ++k) {
    const bool done = result.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
    if (done && k >= cycles) {
      break;
    }
    loop.cycle();
    if (k % 10 == 9) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // the executor's timers
    }
  }
  f = figures(label, controller->log, t0);
  if (result.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
    f.error_code = static_cast<int8_t>(result.get().result->error_code);
  }
  loop.switch_to({}, {name});
  return f;
}

std::string table(const std::vector<Figures> & runs)
{
  std::string out =
    "| controller | cycles | RMS (mrad) | peak (mrad) | final (mrad) | RMS effort (N m) | "
    "max asked (N m) | joint-cycles over limit | update median (µs) | p99 (µs) | result |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto & f : runs) {
    char row[512];
    std::snprintf(
      row, sizeof row, "| %s | %d | %.4f | %.4f | %.4f | %.3f | %.3f | %d | %.1f | %.1f | %d |\n",
      f.name.c_str(), f.cycles, f.rms * 1e3, f.peak * 1e3, f.final_error * 1e3, f.rms_effort,
      f.max_effort, f.over_limit, f.median_us, f.p99_us, f.error_code);
    out += row;
  }
  return out;
}

TEST(JtcComparison, mpc_and_joint_trajectory_controller_follow_the_same_trajectory)
{
  const std::string params = parameter_file();
  const std::string jtc_type = "joint_trajectory_controller/JointTrajectoryController";
  std::vector<Figures> runs;
  runs.push_back(run(
      "MPC", std::make_shared<RecordedMpc>(), "mpc_controller", "mpc_ros2_control/MpcController",
      goal(false), params));
  runs.push_back(run(
      "MPC (R / 100)", std::make_shared<RecordedMpc>(), "mpc_low_r",
      "mpc_ros2_control/MpcController", goal(false), params));
  runs.push_back(run(
      "MPC (input_reference: model)", std::make_shared<RecordedMpc>(), "mpc_model_ff",
      "mpc_ros2_control/MpcController", goal(false), params));
  runs.push_back(run(
      "MPC (input_reference: model, S / 100)", std::make_shared<RecordedMpc>(),
      "mpc_model_ff_low_s", "mpc_ros2_control/MpcController", goal(false), params));
  runs.push_back(run("JTC (PID)", std::make_shared<RecordedJtc>(), "jtc", jtc_type, goal(false),
    params));
  runs.push_back(run(
      "JTC (PID + gravity FF)", std::make_shared<RecordedJtc>(), "jtc", jtc_type, goal(true),
      params));
  std::filesystem::remove(params);

  const std::string text = table(runs);
  std::printf("%s", text.c_str());
  if (const char * report = std::getenv("MPC_JTC_REPORT")) {
    std::ifstream load("/proc/loadavg");
    std::string loadavg;
    std::getline(load, loadavg);
    std::ofstream(report, std::ios::app) << "load average: " << loadavg << "\n\n" << text << "\n";
  }
  for (const auto & f : runs) {
    EXPECT_EQ(f.error_code, FollowJointTrajectory::Result::SUCCESSFUL) << f.name;
    EXPECT_GT(f.cycles, static_cast<int>(kDuration / kPeriod)) << f.name;
    EXPECT_LT(f.rms, kTrackingRms) << f.name;
    EXPECT_EQ(f.over_limit, 0) << f.name;
  }
}

}  // namespace

int main(int argc, char ** argv)
{
  ::testing::InitGoogleMock(&argc, argv);
  rclcpp::init(argc, argv);
  const int result = RUN_ALL_TESTS();
  rclcpp::shutdown();
  return result;
}
