// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// A controller_manager at 1 kHz with the simulated RRBot (mpc_ros2_control/RrbotSystem) and the
// MPC loaded as a plugin: read -> update -> write moves the arm. It starts off the upright
// equilibrium, holds where it was at activation, then tracks a setpoint sent on ~/reference;
// the state is read back from the controller's ~/diagnostics topic. The loop runs in simulated
// time (each cycle one period), its executor on a thread of its own as in ros2_control_node.
// Twice: with the hand-written RRBot plant, and with the URDF's dynamics through the C ABI's
// plant (the hardware parameter urdf_path).

#include <gmock/gmock.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <future>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "controller_manager/controller_manager.hpp"
#include "controller_manager_msgs/srv/switch_controller.hpp"
#include "lifecycle_msgs/msg/state.hpp"
#include "rclcpp/rclcpp.hpp"
#include "std_msgs/msg/float64_multi_array.hpp"

namespace
{

using controller_interface::return_type;
using Float64MultiArray = std_msgs::msg::Float64MultiArray;

constexpr char kName[] = "mpc_controller";
constexpr double kPeriod = 0.001;

std::string read_file(const std::string & path)
{
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

void replace_all(std::string & text, const std::string & from, const std::string & to)
{
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

/// The RRBot's URDF with the simulated RRBot as its hardware, started at q = (0.02, -0.01);
/// with `urdf_plant`, the hardware simulates the URDF file itself (`urdf_path`).
std::string rrbot_simulated(bool urdf_plant)
{
  std::string urdf = read_file(MPC_RRBOT_URDF);
  std::string plugin = "<plugin>mpc_ros2_control/RrbotSystem</plugin>";
  if (urdf_plant) {
    plugin += std::string("<param name=\"urdf_path\">") + MPC_RRBOT_URDF + "</param>";
  }
  replace_all(urdf, "<plugin>rrbot/SimulatedRRBot</plugin>", plugin);
  const std::string initial = "<param name=\"initial_value\">0.0</param>";
  const auto first = urdf.find(initial);
  const auto second = urdf.find(initial, first + 1);
  EXPECT_NE(second, std::string::npos) << "the URDF's initial positions";
  urdf.replace(second, initial.size(), "<param name=\"initial_value\">-0.01</param>");
  urdf.replace(first, initial.size(), "<param name=\"initial_value\">0.02</param>");
  return urdf;
}

void run_the_loop(bool urdf_plant)
{
  auto executor = std::make_shared<rclcpp::executors::SingleThreadedExecutor>();
  rclcpp::NodeOptions options = controller_manager::get_cm_node_options();
  options.arguments({"--ros-args", "--params-file", MPC_RRBOT_CONTROLLERS_YAML});
  auto cm = std::make_shared<controller_manager::ControllerManager>(
    executor, rrbot_simulated(urdf_plant), true, "controller_manager", "", options);
  ASSERT_EQ(cm->get_update_rate(), 1000u);

  rclcpp::Time now(0, 0, RCL_ROS_TIME);
  const rclcpp::Duration period = rclcpp::Duration::from_seconds(kPeriod);
  const auto cycle = [&] {
    cm->read(now, period);
    EXPECT_EQ(cm->update(now, period), return_type::OK);
    cm->write(now, period);
    now += period;
  };
  const auto while_running = [&](auto request) {
    auto result = std::async(std::launch::async, request);
    while (result.wait_for(std::chrono::milliseconds(1)) != std::future_status::ready) {
      cycle();
    }
    return result.get();
  };

  ASSERT_NE(cm->load_controller(kName), nullptr);
  ASSERT_EQ(cm->configure_controller(kName), return_type::OK);
  std::thread spinner([&] { executor->spin(); });

  auto client = std::make_shared<rclcpp::Node>("rrbot_loop_client");
  std::mutex mutex;
  std::vector<double> state;  // x from the latest diagnostics
  std::atomic<int> received{0};
  auto diagnostics = client->create_subscription<Float64MultiArray>(
    "/mpc_controller/diagnostics", rclcpp::QoS(10), [&](const Float64MultiArray & msg) {
      std::lock_guard<std::mutex> lock(mutex);
      state.assign(msg.data.begin() + 5, msg.data.begin() + 9);
      ++received;
    });
  auto reference = client->create_publisher<Float64MultiArray>(
    "/mpc_controller/reference", rclcpp::QoS(rclcpp::KeepLast(10)).reliable());
  executor->add_node(client);

  ASSERT_EQ(
    while_running([&] {
      return cm->switch_controller(
        {kName}, {}, controller_manager_msgs::srv::SwitchController::Request::STRICT, true,
        rclcpp::Duration::from_seconds(5.0));
    }),
    return_type::OK);

  const auto latest_state = [&] {
    const int seen = received.load();
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (received.load() == seen && std::chrono::steady_clock::now() < until) {
      cycle();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::lock_guard<std::mutex> lock(mutex);
    return state;
  };

  // Holding: 1 s from the start off the equilibrium (upright is unstable: without the MPC the
  // arm falls).
  for (int k = 0; k < 1000; ++k) {
    cycle();
  }
  auto x = latest_state();
  ASSERT_EQ(x.size(), 4u) << "no diagnostics arrived";
  EXPECT_NEAR(x[0], 0.02, 0.01);
  EXPECT_NEAR(x[2], -0.01, 0.01);

  // Tracking a setpoint from the topic.
  ASSERT_TRUE(
    [&] {
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      while (reference->get_subscription_count() == 0) {
        if (std::chrono::steady_clock::now() > until) {
          return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      return true;
    }());
  Float64MultiArray r;
  r.data = {0.05, 0.0, -0.05, 0.0};
  reference->publish(r);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the executor hands it over
  for (int k = 0; k < 2500; ++k) {
    cycle();
  }
  x = latest_state();
  EXPECT_NEAR(x[0], 0.05, 0.01);
  EXPECT_NEAR(x[2], -0.05, 0.01);

  ASSERT_EQ(
    while_running([&] {
      return cm->switch_controller(
        {}, {kName}, controller_manager_msgs::srv::SwitchController::Request::STRICT, true,
        rclcpp::Duration::from_seconds(5.0));
    }),
    return_type::OK);
  executor->cancel();
  spinner.join();
  executor->remove_node(client);
}

TEST(RrbotLoop, controller_manager_runs_the_mpc_on_the_simulated_rrbot)
{
  run_the_loop(false);
}

TEST(RrbotLoop, controller_manager_runs_the_mpc_on_the_urdf_arm_through_the_c_abi_plant)
{
  run_the_loop(true);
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
