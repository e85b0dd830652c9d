// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// A real controller_manager loads mpc_ros2_control/MpcController by its type (pluginlib), with
// config/rrbot_controllers.yaml as the parameter file, configures it, activates it through a
// switch (its interfaces claimed from the RRBot's hardware, here mock_components/GenericSystem
// in place of the project's simulator) and runs read -> update -> write; then deactivates and
// unloads it. As ros2_controllers' test_load_*_controller tests, plus the switch.

#include <gmock/gmock.h>

#include <chrono>
#include <fstream>
#include <future>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "controller_manager/controller_manager.hpp"
#include "controller_manager_msgs/srv/switch_controller.hpp"
#include "lifecycle_msgs/msg/state.hpp"
#include "rclcpp/rclcpp.hpp"

namespace
{

using controller_interface::return_type;
using lifecycle_msgs::msg::State;

constexpr char kName[] = "mpc_controller";

std::string read_file(const std::string & path)
{
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

/// The RRBot's URDF with mock_components/GenericSystem as its hardware (the URDF names the
/// project's simulator, which is no ROS plugin).
std::string rrbot_with_mock_hardware()
{
  std::string urdf = read_file(MPC_RRBOT_URDF);
  const std::string simulator = "rrbot/SimulatedRRBot";
  const auto at = urdf.find(simulator);
  if (at != std::string::npos) {
    urdf.replace(at, simulator.size(), "mock_components/GenericSystem");
  }
  return urdf;
}

class LoadMpcControllerTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    executor_ = std::make_shared<rclcpp::executors::SingleThreadedExecutor>();
    rclcpp::NodeOptions options = controller_manager::get_cm_node_options();
    // The same file a user hands to ros2_control_node: update_rate and the controller's type.
    options.arguments({"--ros-args", "--params-file", MPC_RRBOT_CONTROLLERS_YAML});
    cm_ = std::make_shared<controller_manager::ControllerManager>(
      executor_, rrbot_with_mock_hardware(), true, "controller_manager", "", options);
  }

  void TearDown() override { cm_.reset(); }

  /// One cycle of controller_manager's real-time loop.
  void cycle()
  {
    const rclcpp::Time now = cm_->get_clock()->now();
    const rclcpp::Duration period = rclcpp::Duration::from_seconds(1.0 / cm_->get_update_rate());
    cm_->read(now, period);
    EXPECT_EQ(cm_->update(now, period), return_type::OK);
    cm_->write(now, period);
  }

  /// Runs `request` (a switch, an unload) on a thread of its own, as the services do, with the
  /// loop running meanwhile: controller_manager completes them in its update.
  template <typename F>
  return_type while_running(F request)
  {
    auto result = std::async(std::launch::async, request);
    while (result.wait_for(std::chrono::milliseconds(1)) != std::future_status::ready) {
      cycle();
    }
    return result.get();
  }

  /// A switch as the spawner asks for it (strict).
  return_type switch_controllers(
    const std::vector<std::string> & activate, const std::vector<std::string> & deactivate)
  {
    return while_running([&] {
      return cm_->switch_controller(
        activate, deactivate, controller_manager_msgs::srv::SwitchController::Request::STRICT,
        true, rclcpp::Duration::from_seconds(5.0));
    });
  }

  std::shared_ptr<rclcpp::Executor> executor_;
  std::shared_ptr<controller_manager::ControllerManager> cm_;
};

TEST_F(LoadMpcControllerTest, loads_configures_activates_updates_and_unloads)
{
  // controller_manager passes its own --params-file on to the controllers it loads.
  EXPECT_EQ(cm_->get_update_rate(), 1000u);
  auto controller = cm_->load_controller(kName);  // the type from the file
  ASSERT_NE(controller, nullptr);
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_UNCONFIGURED);
  // The prediction model from the robot_description controller_manager received.
  ASSERT_EQ(cm_->configure_controller(kName), return_type::OK);
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_INACTIVE);
  EXPECT_EQ(controller->get_update_rate(), 1000u);

  ASSERT_EQ(switch_controllers({kName}, {}), return_type::OK);
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_ACTIVE);
  // Its effort interfaces are claimed, its reference interfaces exported.
  const auto command_interfaces = controller->command_interface_configuration().names;
  EXPECT_THAT(command_interfaces, ::testing::ElementsAre("joint1/effort", "joint2/effort"));
  for (int k = 0; k < 200; ++k) {
    cycle();
  }
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_ACTIVE);

  ASSERT_EQ(switch_controllers({}, {kName}), return_type::OK);
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_INACTIVE);
  controller.reset();
  EXPECT_EQ(while_running([&] { return cm_->unload_controller(kName); }), return_type::OK);
  EXPECT_TRUE(cm_->get_loaded_controllers().empty());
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
