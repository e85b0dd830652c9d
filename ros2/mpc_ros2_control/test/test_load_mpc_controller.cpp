// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// A real controller_manager loads mpc_ros2_control/MpcController by its type (pluginlib), with
// config/rrbot_controllers.yaml as the parameter file, configures it, activates it through a
// switch (its interfaces claimed from the RRBot's hardware, here mock_components/GenericSystem
// in place of the project's simulator) and runs read -> update -> write; then deactivates and
// unloads it. As ros2_controllers' test_load_*_controller tests, plus the switch.

#include <gmock/gmock.h>

#include <memory>
#include <string>

#include "cm_loop.hpp"
#include "lifecycle_msgs/msg/state.hpp"
#include "rclcpp/rclcpp.hpp"

namespace
{

using controller_interface::return_type;
using lifecycle_msgs::msg::State;

constexpr char kName[] = "mpc_controller";

/// The RRBot's URDF with mock_components/GenericSystem as its hardware (the URDF names the
/// project's simulator, which is no ROS plugin).
std::string rrbot_with_mock_hardware()
{
  std::string urdf = mpc_test::read_file(MPC_RRBOT_URDF);
  cm_loop::replace_all(urdf, "rrbot/SimulatedRRBot", "mock_components/GenericSystem");
  return urdf;
}

class LoadMpcControllerTest : public ::testing::Test
{
protected:
  // The same file a user hands to ros2_control_node: update_rate and the controller's type.
  cm_loop::Loop loop_{rrbot_with_mock_hardware(), MPC_RRBOT_CONTROLLERS_YAML, 0.001};
};

TEST_F(LoadMpcControllerTest, loads_configures_activates_updates_and_unloads)
{
  // controller_manager passes its own --params-file on to the controllers it loads.
  auto & cm = loop_.cm();
  EXPECT_EQ(cm.get_update_rate(), 1000u);
  auto controller = cm.load_controller(kName);  // the type from the file
  ASSERT_NE(controller, nullptr);
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_UNCONFIGURED);
  // The prediction model from the robot_description controller_manager received.
  ASSERT_EQ(cm.configure_controller(kName), return_type::OK);
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_INACTIVE);
  EXPECT_EQ(controller->get_update_rate(), 1000u);

  loop_.switch_to({kName}, {});
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_ACTIVE);
  // Its effort interfaces are claimed, its reference interfaces exported.
  const auto command_interfaces = controller->command_interface_configuration().names;
  EXPECT_THAT(command_interfaces, ::testing::ElementsAre("joint1/effort", "joint2/effort"));
  loop_.run(200);
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_ACTIVE);

  loop_.switch_to({}, {kName});
  EXPECT_EQ(controller->get_lifecycle_state().id(), State::PRIMARY_STATE_INACTIVE);
  controller.reset();
  EXPECT_EQ(loop_.while_running([&] {return cm.unload_controller(kName);}), return_type::OK);
  EXPECT_TRUE(cm.get_loaded_controllers().empty());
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
