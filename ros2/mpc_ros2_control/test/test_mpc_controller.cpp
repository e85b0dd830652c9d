// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.
//
// mpc_ros2_control/MpcController driven as controller_manager drives a controller, in the style
// of ros2_controllers' tests: loaded through pluginlib by its exported name, initialised with
// the parameter file config/rrbot_controllers.yaml and the RRBot URDF as robot_description,
// configured, given loaned interfaces, activated, updated at 1 kHz against the RRBot plant
// (include/mpc_ros2_control/rrbot_plant.hpp), deactivated; chained mode through its exported
// reference interfaces; a reference on ~/reference and a live retune through the parameter
// service; every update() counted for heap operations on its thread.
//
// The test binary also links the C ABI (mpc-capi) itself, to compare the plugin's refusals
// with the library's own messages and to read the parameter file as the library does.

#include <dlfcn.h>
#include <gmock/gmock.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <future>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "controller_interface/chainable_controller_interface.hpp"
#include "hardware_interface/handle.hpp"
#include "hardware_interface/loaned_command_interface.hpp"
#include "hardware_interface/loaned_state_interface.hpp"
#include "lifecycle_msgs/msg/state.hpp"
#include "pluginlib/class_loader.hpp"
#include "rclcpp/rclcpp.hpp"
#include "std_msgs/msg/float64_multi_array.hpp"

#include "mpc_capi.h"
#include "mpc_ros2_control/rrbot_plant.hpp"

#include "counting_allocator.hpp"
#include "log_capture.hpp"
#include "test_support.hpp"

namespace
{

using Controller = controller_interface::ChainableControllerInterface;
using controller_interface::return_type;
using lifecycle_msgs::msg::State;
using Float64MultiArray = std_msgs::msg::Float64MultiArray;
using ::testing::ElementsAre;

constexpr char kPlugin[] = "mpc_ros2_control/MpcController";
constexpr char kName[] = "mpc_controller";
constexpr double kPeriod = 0.001;  // update_rate 1000, as in the parameter file

using mpc_test::read_file;

/// The C ABI's message for `R_diag` (or another double array) set to `values` on a controller
/// created from the parameter file: what the plugin must report for the same value.
std::string capi_refusal(const std::string & name, const std::vector<double> & values)
{
  char err[1024] = {0};
  MpcHandle * mpc = mpc_create(read_file(MPC_RRBOT_CONTROLLERS_YAML).c_str(), kName, err, sizeof err);
  if (mpc == nullptr) {
    return std::string("mpc_create failed: ") + err;
  }
  MpcParameters * params = mpc_parameters_new(mpc);
  std::string message;
  if (
    mpc_param_set_double_array(
      params, name.c_str(), values.data(), values.size(), err, sizeof err) != MPC_STATUS_OK)
  {
    message = err;
  } else {
    const std::string urdf = read_file(MPC_RRBOT_URDF);
    if (
      mpc_set_model_urdf(mpc, urdf.c_str(), nullptr, 0, err, sizeof err) == MPC_STATUS_OK &&
      mpc_on_configure(mpc, err, sizeof err) != MPC_STATUS_OK)
    {
      message = err;
    }
  }
  mpc_parameters_free(params);
  mpc_destroy(mpc);
  return message;
}

class MpcControllerTest : public ::testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    loader_ = std::make_unique<pluginlib::ClassLoader<Controller>>(
      "controller_interface", "controller_interface::ChainableControllerInterface");
  }
  static void TearDownTestSuite() { loader_.reset(); }

  void SetUp() override
  {
    controller_ = loader_->createSharedInstance(kPlugin);
    mpc_test::clear_logs();
  }

  void TearDown() override
  {
    executor_.reset();
    controller_.reset();
  }

  /// init() as controller_manager calls it: the parameter file, the URDF controller_manager
  /// received, its update rate; `overrides` go on top of the file.
  return_type init(const std::vector<rclcpp::Parameter> & overrides = {})
  {
    controller_interface::ControllerInterfaceParams params;
    params.controller_name = kName;
    params.robot_description = read_file(MPC_RRBOT_URDF);
    params.update_rate = 1000;
    params.controller_manager_update_rate = 1000;
    params.node_options = controller_->define_custom_node_options();
    params.node_options.arguments({"--ros-args", "--params-file", MPC_RRBOT_CONTROLLERS_YAML});
    params.node_options.parameter_overrides(overrides);
    return controller_->init(params);
  }

  std::uint8_t configure() { return controller_->configure().id(); }
  std::uint8_t activate() { return controller_->get_node()->activate().id(); }
  std::uint8_t deactivate() { return controller_->get_node()->deactivate().id(); }

  /// Loans the interfaces the controller asks for, as controller_manager would, holding the
  /// plant's state `x` and zero efforts.
  void assign_interfaces(const double x[4])
  {
    std::vector<hardware_interface::LoanedCommandInterface> commands;
    for (const auto & name : controller_->command_interface_configuration().names) {
      const auto slash = name.find('/');
      command_itfs_.push_back(std::make_shared<hardware_interface::CommandInterface>(
        name.substr(0, slash), name.substr(slash + 1)));
      EXPECT_TRUE(command_itfs_.back()->set_value(0.0));
      commands.emplace_back(command_itfs_.back(), nullptr);
    }
    std::vector<hardware_interface::LoanedStateInterface> states;
    for (const auto & name : controller_->state_interface_configuration().names) {
      const auto slash = name.find('/');
      state_itfs_.push_back(std::make_shared<hardware_interface::StateInterface>(
        name.substr(0, slash), name.substr(slash + 1)));
      states.emplace_back(state_itfs_.back(), nullptr);
    }
    write_state(x);
    controller_->assign_interfaces(std::move(commands), std::move(states));
  }

  // The state interfaces are joint1/position, joint1/velocity, joint2/position,
  // joint2/velocity: the plant's x = [q1, q1dot, q2, q2dot] in that order.
  void write_state(const double x[4])
  {
    for (std::size_t i = 0; i < state_itfs_.size(); ++i) {
      EXPECT_TRUE(state_itfs_[i]->set_value(x[i]));
    }
  }

  void read_commands(double u[2])
  {
    for (std::size_t i = 0; i < command_itfs_.size(); ++i) {
      u[i] = command_itfs_[i]->get_optional().value_or(NAN);
    }
  }

  /// One cycle at time step k: the update with this thread's heap operations counted, then
  /// the plant advanced by one period under the command written.
  return_type cycle(int k, double x[4])
  {
    mpc_test::start_counting();
    const return_type r = controller_->update(
      rclcpp::Time(0, 0, RCL_ROS_TIME) + rclcpp::Duration::from_seconds(k * kPeriod),
      rclcpp::Duration::from_seconds(kPeriod));
    const mpc_test::HeapCounts c = mpc_test::stop_counting();
    allocations_ += c.allocations;
    frees_ += c.frees;
    double u[2];
    read_commands(u);
    Rrbot::step(x, u, kPeriod);
    write_state(x);
    return r;
  }

  /// An executor spinning the controller's node (and `others`) on a thread of its own, as
  /// controller_manager's executor does while the real-time thread updates.
  void spin_in_background(const std::vector<rclcpp::Node::SharedPtr> & others = {})
  {
    executor_ = std::make_unique<mpc_test::Spinner>();
    executor_->executor()->add_node(controller_->get_node()->get_node_base_interface());
    for (const auto & node : others) {
      executor_->executor()->add_node(node);
    }
    executor_->start();
  }

  static std::unique_ptr<pluginlib::ClassLoader<Controller>> loader_;
  std::shared_ptr<Controller> controller_;
  std::vector<hardware_interface::CommandInterface::SharedPtr> command_itfs_;
  std::vector<hardware_interface::StateInterface::SharedPtr> state_itfs_;
  std::unique_ptr<mpc_test::Spinner> executor_;
  long allocations_ = 0;
  long frees_ = 0;
};

std::unique_ptr<pluginlib::ClassLoader<Controller>> MpcControllerTest::loader_;

using mpc_test::wait_for;

// ----------------------------------------------------------------------------- loading

TEST_F(MpcControllerTest, pluginlib_finds_the_exported_class)
{
  const auto classes = loader_->getDeclaredClasses();
  EXPECT_NE(std::find(classes.begin(), classes.end(), kPlugin), classes.end());
  EXPECT_THAT(loader_->getClassLibraryPath(kPlugin), ::testing::EndsWith("libmpc_ros2_control.so"));
  ASSERT_NE(controller_, nullptr);
}

TEST_F(MpcControllerTest, the_parameter_file_is_accepted_by_the_library_too)
{
  // The same file through the C ABI: every key of mpc_controller's section is the library's.
  char err[1024] = {0};
  MpcHandle * mpc = mpc_create(read_file(MPC_RRBOT_CONTROLLERS_YAML).c_str(), kName, err, sizeof err);
  ASSERT_NE(mpc, nullptr) << err;
  const std::string urdf = read_file(MPC_RRBOT_URDF);
  EXPECT_EQ(mpc_set_model_urdf(mpc, urdf.c_str(), nullptr, 0, err, sizeof err), MPC_STATUS_OK) << err;
  EXPECT_EQ(mpc_on_configure(mpc, err, sizeof err), MPC_STATUS_OK) << err;
  mpc_destroy(mpc);
}

TEST_F(MpcControllerTest, the_heap_counter_sees_the_plugins_allocations)
{
  // Every dynamic reference to malloc resolves to the counting one, the plugin's (its C++ and
  // its Rust library's, which import malloc & co. from the dynamic linker) included...
  EXPECT_EQ(dlsym(RTLD_DEFAULT, "malloc"), reinterpret_cast<void *>(&malloc));
  EXPECT_EQ(dlsym(RTLD_DEFAULT, "free"), reinterpret_cast<void *>(&free));
  // ...and a call into the plugin that allocates is counted: without this, the zeros below
  // could be a blind counter's.
  ASSERT_EQ(init(), return_type::OK);
  ASSERT_EQ(configure(), State::PRIMARY_STATE_INACTIVE);
  mpc_test::start_counting();
  const auto names = controller_->state_interface_configuration().names;  // copies 4 strings
  const mpc_test::HeapCounts c = mpc_test::stop_counting();
  EXPECT_GE(c.allocations, 1);
  EXPECT_EQ(names.size(), 4u);
}

// ----------------------------------------------------------------------- configuration

TEST_F(MpcControllerTest, configures_from_the_parameter_file)
{
  ASSERT_EQ(init(), return_type::OK);
  auto node = controller_->get_node();
  EXPECT_EQ(node->get_parameter("prediction_horizon").as_int(), 20);
  EXPECT_THAT(node->get_parameter("Q_diag").as_double_array(), ElementsAre(100.0, 300.0, 100.0, 300.0));
  EXPECT_THAT(node->get_parameter("joints").as_string_array(), ElementsAre("joint1", "joint2"));
  EXPECT_TRUE(controller_->command_interface_configuration().names.empty());  // until configure

  ASSERT_EQ(configure(), State::PRIMARY_STATE_INACTIVE);
  const auto commands = controller_->command_interface_configuration();
  EXPECT_EQ(commands.type, controller_interface::interface_configuration_type::INDIVIDUAL);
  EXPECT_THAT(commands.names, ElementsAre("joint1/effort", "joint2/effort"));
  const auto states = controller_->state_interface_configuration();
  EXPECT_EQ(states.type, controller_interface::interface_configuration_type::INDIVIDUAL);
  EXPECT_THAT(
    states.names,
    ElementsAre("joint1/position", "joint1/velocity", "joint2/position", "joint2/velocity"));
  EXPECT_TRUE(mpc_test::logged_containing("configured: nx = 4, nu = 2, N = 20, 34 diagnostics values"));
}

TEST_F(MpcControllerTest, refuses_a_bad_value_with_the_libraries_message)
{
  const std::vector<double> negative = {-0.05, 0.05};
  const std::string expected = capi_refusal("R_diag", negative);
  ASSERT_FALSE(expected.empty()) << "the C ABI accepts a negative R_diag";
  ASSERT_THAT(expected, ::testing::HasSubstr("R_diag"));
  // Refused at load (the setter) or at configure (the whole set checked): never configured,
  // and the library's own words in the log.
  if (init({rclcpp::Parameter("R_diag", negative)}) == return_type::OK) {
    EXPECT_NE(configure(), State::PRIMARY_STATE_INACTIVE);
  }
  EXPECT_TRUE(mpc_test::logged_containing(expected)) << "expected in the log: " << expected;
}

TEST_F(MpcControllerTest, refuses_an_array_of_the_wrong_length_with_the_libraries_message)
{
  const std::vector<double> three = {100.0, 300.0, 100.0};
  const std::string expected = capi_refusal("Q_diag", three);
  ASSERT_FALSE(expected.empty()) << "the C ABI accepts a Q_diag of 3 values for nx = 4";
  if (init({rclcpp::Parameter("Q_diag", three)}) == return_type::OK) {
    EXPECT_NE(configure(), State::PRIMARY_STATE_INACTIVE);
  }
  EXPECT_TRUE(mpc_test::logged_containing(expected)) << "expected in the log: " << expected;
}

TEST_F(MpcControllerTest, refuses_a_parameter_of_the_wrong_type_at_load)
{
  // `dt: 1` is an integer to ROS; the table says double.
  EXPECT_NE(init({rclcpp::Parameter("dt", 1)}), return_type::OK);
  EXPECT_TRUE(mpc_test::logged_containing("declaring the parameters failed"));
}

// ---------------------------------------------------------------- interfaces, lifecycle

TEST_F(MpcControllerTest, claims_activates_updates_deactivates_and_releases)
{
  ASSERT_EQ(init(), return_type::OK);
  ASSERT_EQ(configure(), State::PRIMARY_STATE_INACTIVE);
  double x[4] = {0.02, 0.0, -0.01, 0.0};
  assign_interfaces(x);
  ASSERT_EQ(activate(), State::PRIMARY_STATE_ACTIVE);
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(cycle(k, x), return_type::OK);
  }
  double u[2];
  read_commands(u);
  EXPECT_TRUE(std::isfinite(u[0]) && std::isfinite(u[1]));
  EXPECT_TRUE(u[0] != 0.0 || u[1] != 0.0) << "no effort written";
  ASSERT_EQ(deactivate(), State::PRIMARY_STATE_INACTIVE);
  controller_->release_interfaces();

  // Without its interfaces it refuses to activate, naming the first one missing.
  EXPECT_NE(activate(), State::PRIMARY_STATE_ACTIVE);
  EXPECT_TRUE(mpc_test::logged_containing("interface 'joint1/position' was not assigned"));
}

TEST_F(MpcControllerTest, a_nan_state_makes_update_return_error_after_writing_the_fallback)
{
  ASSERT_EQ(init(), return_type::OK);
  ASSERT_EQ(configure(), State::PRIMARY_STATE_INACTIVE);
  double x[4] = {0.0, 0.0, 0.0, 0.0};
  assign_interfaces(x);
  ASSERT_EQ(activate(), State::PRIMARY_STATE_ACTIVE);
  ASSERT_EQ(cycle(0, x), return_type::OK);
  double nan_state[4] = {0.0, NAN, 0.0, 0.0};
  write_state(nan_state);
  EXPECT_EQ(
    controller_->update(rclcpp::Time(0, 1000000, RCL_ROS_TIME), rclcpp::Duration::from_seconds(kPeriod)),
    return_type::ERROR);
  double u[2];
  read_commands(u);
  EXPECT_TRUE(std::isfinite(u[0]) && std::isfinite(u[1])) << "a NaN reached a command";
}

// ----------------------------------------------------------- the closed loop, real time

TEST_F(MpcControllerTest, tracks_a_reference_from_the_topic_without_heap_operations_in_update)
{
  ASSERT_EQ(init(), return_type::OK);
  ASSERT_EQ(configure(), State::PRIMARY_STATE_INACTIVE);
  double x[4] = {0.02, 0.0, -0.01, 0.0};
  assign_interfaces(x);
  ASSERT_EQ(activate(), State::PRIMARY_STATE_ACTIVE);

  auto client = std::make_shared<rclcpp::Node>("reference_publisher");
  // Reliable, deep: what the controller's subscription offers; a burst must all arrive.
  auto publisher = client->create_publisher<Float64MultiArray>(
    "/mpc_controller/reference", rclcpp::QoS(rclcpp::KeepLast(100)).reliable());
  Float64MultiArray last_diagnostics;
  std::atomic<int> diagnostics_received{0};
  auto subscription = client->create_subscription<Float64MultiArray>(
    "/mpc_controller/diagnostics", rclcpp::QoS(10),
    [&](const Float64MultiArray & msg) {
      if (diagnostics_received.load() == 0) {
        last_diagnostics = msg;
      }
      ++diagnostics_received;
    });
  // Spun by hand here, so that the two messages below are both waiting when it next runs.
  rclcpp::executors::SingleThreadedExecutor executor;
  executor.add_node(controller_->get_node()->get_node_base_interface());
  executor.add_node(client);
  const auto spin_until = [&](auto done) {
    return wait_for([&] {
      executor.spin_some(std::chrono::milliseconds(10));
      return done();
    });
  };
  ASSERT_TRUE(spin_until([&] { return publisher->get_subscription_count() > 0; }));

  const std::vector<double> r = {0.05, 0.0, -0.05, 0.0};
  for (int k = 0; k < 3000; ++k) {
    if (k == 500) {
      Float64MultiArray bad;
      bad.data = {0.0, 0.0, 0.0};  // the wrong length: logged and dropped
      Float64MultiArray good;
      good.data = r;
      // Back to back, before the executor runs: with a depth-1 subscription only the second
      // would arrive and the bad one would go unreported.
      publisher->publish(bad);
      publisher->publish(good);
      ASSERT_TRUE(spin_until([&] {
        return mpc_test::logged_containing("~/reference: 3 values dropped");
      })) << "the bad reference was never seen";
      // The good one, handed over by the executor, is picked up at the next cycle's start.
      executor.spin_some(std::chrono::milliseconds(50));
    }
    ASSERT_EQ(cycle(k, x), return_type::OK) << "cycle " << k;
  }
  EXPECT_EQ(allocations_, 0) << "heap allocations in update()";
  EXPECT_EQ(frees_, 0) << "heap frees in update()";
  EXPECT_NEAR(x[0], 0.05, 0.01);
  EXPECT_NEAR(x[2], -0.05, 0.01);

  // The diagnostics topic shows the reference the library holds (r1, fields 5 + nx ...).
  diagnostics_received = 0;
  ASSERT_TRUE(spin_until([&] {
    cycle(3000, x);
    return diagnostics_received.load() > 0;
  }));
  ASSERT_EQ(last_diagnostics.data.size(), 34u);
  EXPECT_EQ(last_diagnostics.data[0], 4.0);
  EXPECT_EQ(last_diagnostics.data[1], 2.0);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(last_diagnostics.data[5 + 4 + i], r[i]) << "r1[" << i << "]";
  }
  ASSERT_EQ(deactivate(), State::PRIMARY_STATE_INACTIVE);
}

TEST_F(MpcControllerTest, runs_along_plan_with_the_estimator_from_its_parameters_without_heap_operations)
{
  // The time-varying prediction model (the library re-linearises robot_description along the
  // plan) and the Kalman estimator: plain library parameters, passed through as any other.
  ASSERT_EQ(
    init({rclcpp::Parameter("prediction_model", "along_plan"), rclcpp::Parameter("estimator", "kalman")}),
    return_type::OK);
  ASSERT_EQ(configure(), State::PRIMARY_STATE_INACTIVE);
  // 34 values and the estimator's block (its model code, x-hat, d-hat).
  EXPECT_TRUE(mpc_test::logged_containing("configured: nx = 4, nu = 2, N = 20, 41 diagnostics values"));
  double x[4] = {0.02, 0.0, -0.01, 0.0};
  assign_interfaces(x);
  ASSERT_EQ(activate(), State::PRIMARY_STATE_ACTIVE);
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(cycle(k, x), return_type::OK) << "cycle " << k;
  }
  EXPECT_EQ(allocations_, 0) << "heap allocations in update()";
  EXPECT_EQ(frees_, 0) << "heap frees in update()";
  // It holds where it was activated.
  EXPECT_NEAR(x[0], 0.02, 0.005);
  EXPECT_NEAR(x[2], -0.01, 0.005);
  ASSERT_EQ(deactivate(), State::PRIMARY_STATE_INACTIVE);
}

TEST_F(MpcControllerTest, retunes_live_through_the_parameter_service)
{
  ASSERT_EQ(init(), return_type::OK);
  ASSERT_EQ(configure(), State::PRIMARY_STATE_INACTIVE);
  double x[4] = {0.02, 0.0, -0.01, 0.0};
  assign_interfaces(x);
  ASSERT_EQ(activate(), State::PRIMARY_STATE_ACTIVE);
  auto client_node = std::make_shared<rclcpp::Node>("retuner");
  auto client = std::make_shared<rclcpp::AsyncParametersClient>(client_node, kName);
  spin_in_background({client_node});
  ASSERT_TRUE(client->wait_for_service(std::chrono::seconds(5)));
  const auto set = [&](const rclcpp::Parameter & p) {
    auto future = client->set_parameters({p});
    EXPECT_EQ(future.wait_for(std::chrono::seconds(5)), std::future_status::ready);
    return future.get().at(0);
  };

  for (int k = 0; k < 200; ++k) {
    ASSERT_EQ(cycle(k, x), return_type::OK);
  }
  // A live weight: taken, and the loop goes on without heap operations in update().
  const auto taken = set(rclcpp::Parameter("Q_diag", std::vector<double>{200.0, 300.0, 200.0, 300.0}));
  EXPECT_TRUE(taken.successful) << taken.reason;
  for (int k = 200; k < 600; ++k) {
    ASSERT_EQ(cycle(k, x), return_type::OK);
  }
  EXPECT_EQ(allocations_, 0);
  EXPECT_EQ(frees_, 0);
  EXPECT_THAT(
    controller_->get_node()->get_parameter("Q_diag").as_double_array(),
    ElementsAre(200.0, 300.0, 200.0, 300.0));

  // A refused weight: the library's message, and nothing changed.
  const std::vector<double> negative = {-1.0, 300.0, 200.0, 300.0};
  const auto refused = set(rclcpp::Parameter("Q_diag", negative));
  EXPECT_FALSE(refused.successful);
  EXPECT_EQ(refused.reason, capi_refusal("Q_diag", negative));
  EXPECT_THAT(
    controller_->get_node()->get_parameter("Q_diag").as_double_array(),
    ElementsAre(200.0, 300.0, 200.0, 300.0));

  // A structural parameter is read-only to ROS: change the file and reload.
  const auto read_only = set(rclcpp::Parameter("prediction_horizon", 30));
  EXPECT_FALSE(read_only.successful);
  for (int k = 600; k < 700; ++k) {
    ASSERT_EQ(cycle(k, x), return_type::OK);
  }
  ASSERT_EQ(deactivate(), State::PRIMARY_STATE_INACTIVE);
}

// ----------------------------------------------------------------------------- chaining

TEST_F(MpcControllerTest, chained_mode_follows_the_exported_reference_interfaces)
{
  ASSERT_EQ(init(), return_type::OK);
  ASSERT_EQ(configure(), State::PRIMARY_STATE_INACTIVE);
  // What controller_manager does for a chainable controller once configured.
  const auto references = controller_->export_reference_interfaces();
  ASSERT_EQ(references.size(), 4u);
  std::vector<std::string> names;
  for (const auto & r : references) {
    names.push_back(r->get_name());
  }
  EXPECT_THAT(
    names, ElementsAre(
             "mpc_controller/joint1/position", "mpc_controller/joint1/velocity",
             "mpc_controller/joint2/position", "mpc_controller/joint2/velocity"));
  ASSERT_TRUE(controller_->set_chained_mode(true));
  EXPECT_TRUE(controller_->is_in_chained_mode());

  double x[4] = {0.02, 0.0, -0.01, 0.0};
  assign_interfaces(x);
  ASSERT_EQ(activate(), State::PRIMARY_STATE_ACTIVE);
  // At activation the reference interfaces hold the measured state.
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(references[i]->get_optional().value_or(NAN), x[i]);
  }
  // An upstream controller writes them (its command interfaces) before each update; here it
  // holds a setpoint from cycle 500 on (the C ABI test's), and once writes a NaN, which the
  // MPC skips.
  const std::vector<double> r = {0.05, 0.0, -0.05, 0.0};
  for (int k = 0; k < 3000; ++k) {
    if (k == 500) {
      for (std::size_t i = 0; i < 4; ++i) {
        ASSERT_TRUE(references[i]->set_value(r[i]));
      }
    }
    if (k == 1000) {
      ASSERT_TRUE(references[1]->set_value(std::numeric_limits<double>::quiet_NaN()));
    }
    if (k == 1001) {
      ASSERT_TRUE(references[1]->set_value(r[1]));
    }
    ASSERT_EQ(cycle(k, x), return_type::OK) << "cycle " << k;
  }
  EXPECT_EQ(allocations_, 0);
  EXPECT_EQ(frees_, 0);
  EXPECT_NEAR(x[0], r[0], 0.01);
  EXPECT_NEAR(x[2], r[2], 0.01);
  ASSERT_EQ(deactivate(), State::PRIMARY_STATE_INACTIVE);
  ASSERT_TRUE(controller_->set_chained_mode(false));
}

}  // namespace

int main(int argc, char ** argv)
{
  ::testing::InitGoogleMock(&argc, argv);
  rclcpp::init(argc, argv);
  mpc_test::capture_logs();
  const int result = RUN_ALL_TESTS();
  rclcpp::shutdown();
  return result;
}
