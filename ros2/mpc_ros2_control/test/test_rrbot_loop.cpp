// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// A controller_manager at 1 kHz with the simulated RRBot (mpc_ros2_control/RrbotSystem) and the
// MPC loaded as a plugin: read -> update -> write moves the arm. It starts off the upright
// equilibrium, holds where it was at activation, then tracks a setpoint sent on ~/reference;
// the state is read back from the controller's ~/diagnostics topic. The loop runs in simulated
// time (each cycle one period), its executor on a thread of its own as in ros2_control_node
// (test/cm_loop.hpp). Twice: with the hand-written RRBot plant, and with the URDF's dynamics
// through the C ABI's plant (the hardware parameter urdf_path).

#include <gmock/gmock.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "cm_loop.hpp"
#include "rclcpp/rclcpp.hpp"
#include "std_msgs/msg/float64_multi_array.hpp"

namespace
{

using Float64MultiArray = std_msgs::msg::Float64MultiArray;

constexpr char kName[] = "mpc_controller";
constexpr double kPeriod = 0.001;

void run_the_loop(bool urdf_plant)
{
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
  // Declared after what its executor's callbacks use, so that it stops spinning first.
  cm_loop::Loop loop(cm_loop::rrbot_simulated(urdf_plant), MPC_RRBOT_CONTROLLERS_YAML, kPeriod);
  ASSERT_EQ(loop.cm().get_update_rate(), 1000u);
  loop.add_node(client);
  loop.start(kName);

  const auto latest_state = [&] {
    const int seen = received.load();
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (received.load() == seen && std::chrono::steady_clock::now() < until) {
      loop.cycle();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::lock_guard<std::mutex> lock(mutex);
    return state;
  };

  // Holding: 1 s from the start off the equilibrium (upright is unstable: without the MPC the
  // arm falls).
  loop.run(1000);
  auto x = latest_state();
  ASSERT_EQ(x.size(), 4u) << "no diagnostics arrived";
  EXPECT_NEAR(x[0], cm_loop::kInitialQ1, 0.01);
  EXPECT_NEAR(x[2], cm_loop::kInitialQ2, 0.01);

  // Tracking a setpoint from the topic.
  ASSERT_TRUE(cm_loop::wait_for([&] {return reference->get_subscription_count() > 0;}));
  Float64MultiArray r;
  r.data = {0.05, 0.0, -0.05, 0.0};
  reference->publish(r);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the executor hands it over
  loop.run(2500);
  x = latest_state();
  EXPECT_NEAR(x[0], 0.05, 0.01);
  EXPECT_NEAR(x[2], -0.05, 0.01);

  loop.switch_to({}, {kName});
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
