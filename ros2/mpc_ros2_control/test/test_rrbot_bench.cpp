// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// The RRBot under a controller_manager at 1 kHz against the same scenario in `rrbot sim`: the
// simulated RRBot (mpc_ros2_control/RrbotSystem) starts at q = (0.02, -0.01) at rest, the MPC
// (config/rrbot_controllers.yaml) is activated and sent the upright setpoint (all zero) on
// ~/reference, and the loop runs read -> update -> write in simulated time (each cycle one
// period) for MPC_BENCH_SECONDS (default 2 s). Measured: the position RMS error over every
// cycle (the metric of `rrbot sim`'s report: both joints' positions against the reference,
// from the state each update saw), the wall time of controller_manager's update() (median,
// p99) and the heap allocations of this thread per update() (the test binary counts them).
//
// The reference figure comes from the rrbot CLI in the same run, on the same parameter file
// with the same initial state and a constant zero reference (`cargo run -p rrbot -- sim
// --config ... --initial-state 0.02,0,-0.01,0 --amplitude 0`); the position RMS must agree
// within 10 %. The figures are printed as one `bench:` line; a longer MPC_BENCH_SECONDS makes
// this the measurement of docs/benchmarks.md.

#include <gmock/gmock.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

double bench_seconds()
{
  const char * text = std::getenv("MPC_BENCH_SECONDS");
  const double seconds = text == nullptr ? 2.0 : std::atof(text);
  return seconds > 0.0 && std::isfinite(seconds) ? seconds : 2.0;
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

/// `rrbot sim` on the same scenario (the debug build of the workspace's rrbot CLI, run by
/// cargo); its position RMS, or NaN with the reason in `why`.
double rrbot_sim_position_rms(double seconds, std::string & why)
{
  char dir_template[] = "/tmp/mpc_rrbot_bench_XXXXXX";
  const char * dir = mkdtemp(dir_template);
  if (dir == nullptr) {
    why = "cannot make a temporary directory";
    return std::nan("");
  }
  const std::string out = std::string(dir) + "/run";
  const std::string log = std::string(dir) + "/rrbot.log";
  std::ostringstream cmd;
  cmd << '"' << MPC_CARGO << "\" run -q -p rrbot --manifest-path \"" << MPC_WORKSPACE
      << "/Cargo.toml\" --target-dir \"" << MPC_CARGO_TARGET << "\" -- sim --config \""
      << MPC_RRBOT_CONTROLLERS_YAML << "\" --duration " << seconds << " --initial-state "
      << cm_loop::kInitialQ1 << ",0," << cm_loop::kInitialQ2 << ",0 --amplitude 0 --no-plots"
      << " --out \"" << out << "\" > \"" << log << "\" 2>&1";
  std::printf("rrbot sim: %s\n", cmd.str().c_str());
  if (std::system(cmd.str().c_str()) != 0) {
    why = "rrbot sim failed: " + cm_loop::read_file(log);
    return std::nan("");
  }
  const double rms = position_rms_from_report(cm_loop::read_file(out + "/report.md"));
  if (!std::isfinite(rms)) {
    why = "no `pos RMS` in " + out + "/report.md";
  }
  return rms;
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

/// The scenario under controller_manager: activation, the zero setpoint, `cycles` cycles.
BenchResult run_under_controller_manager(int cycles)
{
  BenchResult result;
  result.cycles = cycles;
  auto client = std::make_shared<rclcpp::Node>("rrbot_bench_client");
  auto reference = client->create_publisher<Float64MultiArray>(
    "/mpc_controller/reference", rclcpp::QoS(rclcpp::KeepLast(10)).reliable());
  std::atomic<int> echoed{0};
  auto echo = client->create_subscription<Float64MultiArray>(
    "/mpc_controller/reference", rclcpp::QoS(rclcpp::KeepLast(10)).reliable(),
    [&](const Float64MultiArray &) {++echoed;});
  cm_loop::Loop loop(cm_loop::rrbot_simulated(false), MPC_RRBOT_CONTROLLERS_YAML, kPeriod);
  loop.add_node(client);
  loop.start(kName);
  auto q1 = loop.cm().claim_state("joint1/position");
  auto q2 = loop.cm().claim_state("joint2/position");

  // The setpoint reaches the controller before the first measured cycle: the loop waits (in
  // simulated time nothing passes) until the executor has handed the message on.
  EXPECT_TRUE(cm_loop::wait_for([&] {return reference->get_subscription_count() >= 2;}));
  Float64MultiArray upright;
  upright.data = {0.0, 0.0, 0.0, 0.0};
  reference->publish(upright);
  EXPECT_TRUE(cm_loop::wait_for([&] {return echoed.load() > 0;}));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));

  std::vector<double> update_us(static_cast<std::size_t>(cycles));
  double squared = 0.0;
  long allocations = 0;
  for (int k = 0; k < cycles; ++k) {
    loop.cycle_with([&](auto update) {
      const double e1 = q1.get_optional().value_or(std::nan(""));
      const double e2 = q2.get_optional().value_or(std::nan(""));
      squared += e1 * e1 + e2 * e2;
      mpc_test::start_counting();
      const auto t0 = std::chrono::steady_clock::now();
      update();
      const auto t1 = std::chrono::steady_clock::now();
      allocations += mpc_test::stop_counting().allocations;
      update_us[k] = std::chrono::duration<double, std::micro>(t1 - t0).count();
    });
  }
  std::sort(update_us.begin(), update_us.end());
  result.position_rms = std::sqrt(squared / (2.0 * cycles));
  result.median_us = quantile(update_us, 0.5);
  result.p99_us = quantile(update_us, 0.99);
  result.allocations_per_update = static_cast<double>(allocations) / cycles;
  loop.switch_to({}, {kName});
  return result;
}

TEST(RrbotBench, tracks_under_controller_manager_at_1khz_as_rrbot_sim_does)
{
  const double seconds = bench_seconds();
  std::string why;
  const double expected = rrbot_sim_position_rms(seconds, why);
  ASSERT_TRUE(std::isfinite(expected)) << why;

  const BenchResult r = run_under_controller_manager(static_cast<int>(std::lround(seconds / kPeriod)));
  std::printf(
    "bench: %d cycles at 1 kHz; position RMS %.6f rad (rrbot sim %.6f rad, ratio %.4f); "
    "controller_manager update() median %.1f us, p99 %.1f us; %.3f heap allocations per "
    "update\n",
    r.cycles, r.position_rms, expected, r.position_rms / expected, r.median_us, r.p99_us,
    r.allocations_per_update);
  EXPECT_NEAR(r.position_rms, expected, 0.1 * expected)
    << "position RMS under controller_manager vs rrbot sim on the same scenario";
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
