// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// The MPC plugin under a controller_manager at 1 kHz against the same scenario in the
// project's simulator, on two arms: the RRBot (config/rrbot_controllers.yaml) against
// `rrbot sim`, and example-robot-data's UR5 re-linearised along the plan every cycle
// (config/ur5_controllers.yaml, `prediction_model: along_plan`) against `mpc-sim sim`. Each
// starts at rest off its setpoint, its hardware the package's simulated arm
// (mpc_ros2_control/RrbotSystem: the hand-written RRBot, the UR5's URDF dynamics through the C
// ABI's plant); the MPC is activated and sent the setpoint (all zero: the RRBot upright, the
// UR5 at its mid-range pose) on ~/reference, and the loop runs read -> update -> write in
// simulated time (each cycle one period) for MPC_BENCH_SECONDS (default 2 s). Measured: the
// position RMS error over every cycle (the metric of the simulator's report: every joint's
// position against the setpoint, from the state each update saw), the wall time of
// controller_manager's update() (median, p99) and the heap allocations of this thread per
// update() (the test binary counts them).
//
// The reference figures come from the workspace's CLIs in the same run (built by cargo, debug),
// on the same parameter file with the same initial state and a constant reference
// (`--initial-state ... --amplitude 0`); the position RMS must agree within 10 %. One
// difference is known and left in: the simulator starts an arm with its drives holding it
// against gravity (`initial_effort: static_hold` for the UR5), the hardware component with zero
// effort until the controller's first command. The figures are printed as `bench:` lines; a
// longer MPC_BENCH_SECONDS makes this the measurement of docs/benchmarks.md.

#include <unistd.h>
#include <gmock/gmock.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cm_loop.hpp"
#include "counting_allocator.hpp"
#include "rclcpp/rclcpp.hpp"
#include "std_msgs/msg/float64_multi_array.hpp"

namespace
{

using Float64MultiArray = std_msgs::msg::Float64MultiArray;

constexpr char kName[] = "mpc_controller";
constexpr double kPeriod = 0.001;

/// Simulated seconds per scenario: MPC_BENCH_SECONDS (at least one cycle), else 2; a value
/// that is not a finite number > 0 is named and replaced by 2.
double bench_seconds()
{
  const char * text = std::getenv("MPC_BENCH_SECONDS");
  if (text == nullptr) {
    return 2.0;
  }
  const double seconds = std::atof(text);
  if (!(seconds > 0.0 && std::isfinite(seconds))) {
    std::printf("MPC_BENCH_SECONDS=`%s` is not a finite number of seconds > 0; 2 s instead\n", text);
    return 2.0;
  }
  return std::max(seconds, kPeriod);
}

/// The cells of one Markdown table row (`| a | b |` -> {"a", "b"}).
std::vector<std::string> cells(const std::string & line)
{
  std::vector<std::string> out;
  std::stringstream row(line);
  std::string cell;
  std::getline(row, cell, '|');  // before the first bar
  while (std::getline(row, cell, '|')) {
    const auto first = cell.find_first_not_of(' ');
    const auto last = cell.find_last_not_of(' ');
    out.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
  }
  if (!out.empty() && out.back().empty()) {
    out.pop_back();  // after the last bar
  }
  return out;
}

/// The `pos RMS` of the first run in a report.md's metrics table; NaN when there is none.
double position_rms_from_report(const std::string & report)
{
  std::stringstream lines(report);
  std::string line;
  std::vector<std::string> header;
  while (std::getline(lines, line)) {
    if (header.empty()) {
      if (line.rfind("| run |", 0) == 0) {
        header = cells(line);
      }
      continue;
    }
    if (line.rfind("| :", 0) == 0 || line.rfind("| -", 0) == 0) {
      continue;  // the alignment row
    }
    const auto row = cells(line);
    const auto at = std::find(header.begin(), header.end(), "pos RMS") - header.begin();
    if (static_cast<std::size_t>(at) < row.size()) {
      return std::atof(row[at].c_str());
    }
    break;
  }
  return std::nan("");
}

/// Builds the reference CLIs, rrbot and mpc-sim, in one cargo invocation (so that their
/// shared crates are built once, with one set of features); true when they are built. Cargo's
/// output, on failure, in `why`.
bool build_clis(std::string & why)
{
  static int status = -1;
  const std::string log = "/tmp/mpc_plugin_bench_cargo_" + std::to_string(getpid()) + ".log";
  if (status < 0) {
    std::ostringstream cmd;
    cmd << '"' << MPC_CARGO << "\" build -q --manifest-path \"" << MPC_WORKSPACE
        << "/Cargo.toml\" --target-dir \"" << MPC_CARGO_TARGET
        << "\" -p rrbot -p mpc-sim --features mpc-sim/cli > " << log << " 2>&1";
    std::printf("building the reference CLIs: %s\n", cmd.str().c_str());
    status = std::system(cmd.str().c_str());
    if (status == 0) {
      std::remove(log.c_str());
    }
  }
  if (status != 0) {
    why = "cargo build of rrbot and mpc-sim failed: " + mpc_test::read_file(log);
  }
  return status == 0;
}

/// Runs the workspace's CLI `tool` (rrbot, mpc-sim; debug build) with `args` and
/// `--no-plots --out <fresh dir>`; the position RMS of the run's report (the folder is then
/// removed), or NaN with the reason in `why`.
double cli_position_rms(const std::string & tool, const std::string & args, std::string & why)
{
  char dir_template[] = "/tmp/mpc_plugin_bench_XXXXXX";
  const char * dir = mkdtemp(dir_template);
  if (!build_clis(why) || dir == nullptr) {
    why += dir == nullptr ? "cannot make a temporary directory" : "";
    return std::nan("");
  }
  const std::string out = std::string(dir) + "/run";
  const std::string log = std::string(dir) + "/cli.log";
  std::ostringstream cmd;
  cmd << '"' << MPC_CARGO_TARGET << "/debug/" << tool << "\" " << args << " --no-plots --out \""
      << out << "\" > \"" << log << "\" 2>&1";
  std::printf("reference run: %s\n", cmd.str().c_str());
  if (std::system(cmd.str().c_str()) != 0) {
    why = "the reference run failed: " + mpc_test::read_file(log);
    return std::nan("");
  }
  const double rms = position_rms_from_report(mpc_test::read_file(out + "/report.md"));
  if (!std::isfinite(rms)) {
    why = "no `pos RMS` in " + out + "/report.md";
    return rms;  // the run's folder kept for a look
  }
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
  return rms;
}

/// "a,b,c" of `v`.
std::string joined(const std::vector<double> & v)
{
  std::ostringstream text;
  for (std::size_t i = 0; i < v.size(); ++i) {
    text << (i ? "," : "") << v[i];
  }
  return text.str();
}

/// The value at fraction `p` of sorted `v` (nearest rank).
double quantile(const std::vector<double> & v, double p)
{
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5)];
}

struct BenchResult
{
  int cycles = 0;
  double position_rms = 0.0;
  double median_us = 0.0;
  double p99_us = 0.0;
  double allocations_per_update = 0.0;
};

/// A regulation scenario: the arm of `description` (its hardware the package's simulated arm,
/// started at rest off the setpoint) under a controller_manager with `params_file`, the MPC
/// sent the constant `setpoint` (nx values: q1, q1dot, q2, ...) right after activation.
struct Scenario
{
  std::string description;
  std::string params_file;
  std::vector<std::string> joints;
  std::vector<double> setpoint;
  int cycles = 0;
  /// The controller's `prediction_model` parameter as the file sets it (checked once loaded).
  std::string prediction_model = "fixed";
};

/// The scenario under controller_manager: activation, the setpoint, `cycles` measured cycles.
BenchResult run_under_controller_manager(const Scenario & scenario)
{
  BenchResult result;
  result.cycles = scenario.cycles;
  auto client = std::make_shared<rclcpp::Node>("bench_client");
  auto reference = client->create_publisher<Float64MultiArray>(
    "/mpc_controller/reference", rclcpp::QoS(rclcpp::KeepLast(10)).reliable());
  std::atomic<int> echoed{0};
  auto echo = client->create_subscription<Float64MultiArray>(
    "/mpc_controller/reference", rclcpp::QoS(rclcpp::KeepLast(10)).reliable(),
    [&](const Float64MultiArray &) {++echoed;});
  cm_loop::Loop loop(scenario.description, scenario.params_file, kPeriod);
  loop.add_node(client);
  loop.start(kName);
  for (const auto & spec : loop.cm().get_loaded_controllers()) {
    EXPECT_EQ(
      spec.c->get_node()->get_parameter("prediction_model").as_string(),
      scenario.prediction_model) << "the parameter file's prediction model";
  }
  std::vector<hardware_interface::LoanedStateInterface> positions;
  for (const auto & joint : scenario.joints) {
    positions.push_back(loop.cm().claim_state(joint + "/position"));
  }

  // The setpoint reaches the controller before the first measured cycle: the loop waits (in
  // simulated time nothing passes) until the executor has handed the message on.
  EXPECT_TRUE(cm_loop::wait_for([&] {return reference->get_subscription_count() >= 2;}));
  Float64MultiArray setpoint;
  setpoint.data = scenario.setpoint;
  reference->publish(setpoint);
  EXPECT_TRUE(cm_loop::wait_for([&] {return echoed.load() > 0;}));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));

  std::vector<double> update_us(static_cast<std::size_t>(scenario.cycles));
  double squared = 0.0;
  long allocations = 0;
  for (int k = 0; k < scenario.cycles; ++k) {
    loop.cycle_with([&](auto update) {
      for (std::size_t j = 0; j < positions.size(); ++j) {
        const double e = scenario.setpoint[2 * j] - positions[j].get_optional().value_or(NAN);
        squared += e * e;
      }
      mpc_test::start_counting();
      const auto t0 = std::chrono::steady_clock::now();
      update();
      const auto t1 = std::chrono::steady_clock::now();
      allocations += mpc_test::stop_counting().allocations;
      update_us[k] = std::chrono::duration<double, std::micro>(t1 - t0).count();
    });
  }
  std::sort(update_us.begin(), update_us.end());
  result.position_rms = std::sqrt(squared / static_cast<double>(positions.size() * scenario.cycles));
  result.median_us = quantile(update_us, 0.5);
  result.p99_us = quantile(update_us, 0.99);
  result.allocations_per_update = static_cast<double>(allocations) / scenario.cycles;
  positions.clear();
  loop.switch_to({}, {kName});
  return result;
}

/// Prints the `bench:` line of `what`, checks the RMS against the CLI's `expected` and that
/// update() allocated nothing.
void report(const char * what, const char * cli, const BenchResult & r, double expected)
{
  std::printf(
    "bench: %s, %d cycles at 1 kHz; position RMS %.6f rad (%s %.6f rad, ratio %.4f); "
    "controller_manager update() median %.1f us, p99 %.1f us; %.3f heap allocations per "
    "update\n",
    what, r.cycles, r.position_rms, cli, expected, r.position_rms / expected, r.median_us,
    r.p99_us, r.allocations_per_update);
  EXPECT_NEAR(r.position_rms, expected, 0.1 * expected)
    << "position RMS under controller_manager vs " << cli << " on the same scenario";
  EXPECT_EQ(r.allocations_per_update, 0.0) << "heap allocations in controller_manager's update()";
}

TEST(RrbotBench, tracks_under_controller_manager_at_1khz_as_rrbot_sim_does)
{
  const double seconds = bench_seconds();
  const std::vector<double> start = {cm_loop::kInitialQ1, 0.0, cm_loop::kInitialQ2, 0.0};
  std::string why;
  const double expected = cli_position_rms(
    "rrbot", std::string("sim --config \"") + MPC_RRBOT_CONTROLLERS_YAML + "\" --duration " +
    std::to_string(seconds) + " --initial-state " + joined(start) + " --amplitude 0", why);
  ASSERT_TRUE(std::isfinite(expected)) << why;

  Scenario scenario;
  scenario.description = cm_loop::rrbot_simulated(false);
  scenario.params_file = MPC_RRBOT_CONTROLLERS_YAML;
  scenario.joints = {"joint1", "joint2"};
  scenario.setpoint.assign(4, 0.0);
  scenario.cycles = static_cast<int>(std::lround(seconds / kPeriod));
  report("RRBot", "rrbot sim", run_under_controller_manager(scenario), expected);
}

/// The UR5's URDF file of example-robot-data, or "" (EXAMPLE_ROBOT_DATA_ROBOTS, which
/// .ci/test-ros2-plugin.sh sets from the Python that has the package).
std::string ur5_urdf_path()
{
  const char * robots = std::getenv("EXAMPLE_ROBOT_DATA_ROBOTS");
  const std::string path =
    std::string(robots == nullptr ? "" : robots) + "/ur_description/urdf/ur5_robot.urdf";
  return robots != nullptr && std::ifstream(path).good() ? path : "";
}

/// The UR5 with a <ros2_control> tag: the package's simulated arm as hardware (the URDF's
/// dynamics through the C ABI's plant), each joint effort-commanded, started at `q0`.
std::string ur5_simulated(
  const std::string & path, const std::vector<std::string> & joints, const std::vector<double> & q0)
{
  std::ostringstream tag;
  tag << "<ros2_control name=\"ur5\" type=\"system\"><hardware>"
      << "<plugin>mpc_ros2_control/RrbotSystem</plugin><param name=\"urdf_path\">" << path
      << "</param></hardware>";
  for (std::size_t j = 0; j < joints.size(); ++j) {
    tag << "<joint name=\"" << joints[j] << "\"><command_interface name=\"effort\"/>"
        << "<state_interface name=\"position\"><param name=\"initial_value\">" << q0[j]
        << "</param></state_interface><state_interface name=\"velocity\"/></joint>";
  }
  tag << "</ros2_control></robot>";
  std::string urdf = mpc_test::read_file(path);
  cm_loop::replace_all(urdf, "</robot>", tag.str());
  return urdf;
}

TEST(Ur5Bench, tracks_along_plan_under_controller_manager_at_1khz_as_mpc_sim_does)
{
  const std::string path = ur5_urdf_path();
  if (path.empty()) {
    const char * ci = std::getenv("CI");
    ASSERT_FALSE(ci != nullptr && std::string(ci) == "true")
      << "example-robot-data's UR5 was not found (EXAMPLE_ROBOT_DATA_ROBOTS) under CI=true";
    GTEST_SKIP() << "SKIPPED: example-robot-data's UR5 was not found (set "
      "EXAMPLE_ROBOT_DATA_ROBOTS; pip install --no-deps example-robot-data)";
  }
  const double seconds = bench_seconds();
  const std::vector<std::string> joints = {"shoulder_pan_joint", "shoulder_lift_joint",
    "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"};
  // 50 mrad off the URDF's mid-range pose (the setpoint, all zero), alternating in sign.
  const std::vector<double> q0 = {0.05, -0.05, 0.05, -0.05, 0.05, -0.05};
  std::vector<double> start;
  for (double q : q0) {
    start.insert(start.end(), {q, 0.0});
  }
  std::string why;
  const double expected = cli_position_rms(
    "mpc-sim", "sim --urdf \"" + path + "\" --config \"" + MPC_UR5_CONTROLLERS_YAML +
    "\" --prediction-model along_plan --duration " + std::to_string(seconds) +
    " --initial-state " + joined(start) + " --amplitude 0", why);
  ASSERT_TRUE(std::isfinite(expected)) << why;

  Scenario scenario;
  scenario.description = ur5_simulated(path, joints, q0);
  scenario.params_file = MPC_UR5_CONTROLLERS_YAML;
  scenario.joints = joints;
  scenario.setpoint.assign(12, 0.0);
  scenario.prediction_model = "along_plan";
  scenario.cycles = static_cast<int>(std::lround(seconds / kPeriod));
  report("UR5 along_plan", "mpc-sim sim", run_under_controller_manager(scenario), expected);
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
