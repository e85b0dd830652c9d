# mpc_ros2_control: the Rust MPC controller (crate mpc-capi, a staticlib behind a C header)
# as a ros2_control chainable controller plugin. Needs a Rust toolchain (cargo) on PATH.
cmake_minimum_required(VERSION 3.16)
project(mpc_ros2_control LANGUAGES CXX)

if(NOT CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "(GNU|Clang)")
  add_compile_options(-Wall -Wextra -Wpedantic)
endif()

set(THIS_PACKAGE_INCLUDE_DEPENDS
  control_msgs
  controller_interface
  hardware_interface
  pluginlib
  rclcpp
  rclcpp_action
  rclcpp_lifecycle
  realtime_tools
  std_msgs
  trajectory_msgs
)

find_package(ament_cmake REQUIRED)
foreach(dependency IN ITEMS ${THIS_PACKAGE_INCLUDE_DEPENDS})
  find_package(${dependency} REQUIRED)
endforeach()

# ---------------------------------------------------------------- the Rust staticlib
# The Cargo workspace is the repository this package sits in (ros2/mpc_ros2_control -> ../..).
set(MPC_WORKSPACE_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH
  "Root of the mpc Cargo workspace (the directory holding Cargo.toml)")
get_filename_component(MPC_WORKSPACE_ROOT "${MPC_WORKSPACE_ROOT}" ABSOLUTE)
if(NOT EXISTS "${MPC_WORKSPACE_ROOT}/Cargo.toml")
  message(FATAL_ERROR "MPC_WORKSPACE_ROOT=${MPC_WORKSPACE_ROOT} holds no Cargo.toml")
endif()
find_program(CARGO_EXECUTABLE cargo HINTS "$ENV{HOME}/.cargo/bin")
if(NOT CARGO_EXECUTABLE)
  message(FATAL_ERROR "cargo not found: install a Rust toolchain (https://rustup.rs)")
endif()

# Cargo's output stays inside this build directory (nothing is written into the sources),
# unless MPC_CARGO_TARGET_DIR names another (e.g. a target directory shared with other builds).
set(MPC_CARGO_TARGET_DIR "${CMAKE_CURRENT_BINARY_DIR}/cargo-target" CACHE PATH
  "Cargo's --target-dir for the mpc-capi staticlib")
set(MPC_CAPI_LIBRARY
  "${MPC_CARGO_TARGET_DIR}/release/${CMAKE_STATIC_LIBRARY_PREFIX}mpc_capi${CMAKE_STATIC_LIBRARY_SUFFIX}")

# Always run: cargo knows the Rust sources and is a no-op when nothing changed.
add_custom_target(mpc_capi_cargo ALL
  COMMAND "${CARGO_EXECUTABLE}" build --release -p mpc-capi
    --manifest-path "${MPC_WORKSPACE_ROOT}/Cargo.toml"
    --target-dir "${MPC_CARGO_TARGET_DIR}"
  BYPRODUCTS "${MPC_CAPI_LIBRARY}"
  WORKING_DIRECTORY "${MPC_WORKSPACE_ROOT}"
  COMMENT "cargo build --release -p mpc-capi"
  USES_TERMINAL
  VERBATIM
)

add_library(mpc_capi STATIC IMPORTED)
set_target_properties(mpc_capi PROPERTIES
  IMPORTED_LOCATION "${MPC_CAPI_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${MPC_WORKSPACE_ROOT}/mpc-capi/include"
)
add_dependencies(mpc_capi mpc_capi_cargo)

# ---------------------------------------------------------------- the plugin
add_library(mpc_ros2_control SHARED
  src/mpc_controller.cpp
  src/parameter_bridge.cpp
  src/trajectory_server.cpp
)
add_dependencies(mpc_ros2_control mpc_capi_cargo)
target_compile_features(mpc_ros2_control PUBLIC cxx_std_17)
target_include_directories(mpc_ros2_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${MPC_WORKSPACE_ROOT}/mpc-capi/include>
  $<INSTALL_INTERFACE:include/mpc_ros2_control>
)
# The Rust standard library needs these from the C runtime.
target_link_libraries(mpc_ros2_control PRIVATE mpc_capi pthread dl m)
ament_target_dependencies(mpc_ros2_control PUBLIC ${THIS_PACKAGE_INCLUDE_DEPENDS})
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  # Keep the Rust symbols private to this plugin: another plugin in the same controller_manager
  # process may link its own copy of a Rust standard library.
  target_link_options(mpc_ros2_control PRIVATE "LINKER:--exclude-libs,ALL")
endif()

pluginlib_export_plugin_description_file(controller_interface mpc_ros2_control.xml)

# ---------------------------------------------------------------- the simulated RRBot
# A hardware component (mpc_ros2_control/RrbotSystem) so that a controller_manager's loop moves
# an arm: the RRBot plant (include/mpc_ros2_control/rrbot_plant.hpp), or any URDF arm through
# the C ABI's plant, integrated in write().
add_library(mpc_ros2_control_rrbot_system SHARED src/rrbot_system.cpp)
add_dependencies(mpc_ros2_control_rrbot_system mpc_capi_cargo)
target_compile_features(mpc_ros2_control_rrbot_system PUBLIC cxx_std_17)
target_include_directories(mpc_ros2_control_rrbot_system PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${MPC_WORKSPACE_ROOT}/mpc-capi/include>
  $<INSTALL_INTERFACE:include/mpc_ros2_control>
)
target_link_libraries(mpc_ros2_control_rrbot_system PRIVATE mpc_capi pthread dl m)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  # Its own copy of the Rust library, kept private as the controller plugin's is.
  target_link_options(mpc_ros2_control_rrbot_system PRIVATE "LINKER:--exclude-libs,ALL")
endif()
ament_target_dependencies(mpc_ros2_control_rrbot_system PUBLIC hardware_interface pluginlib rclcpp)
pluginlib_export_plugin_description_file(hardware_interface rrbot_system.xml)

install(DIRECTORY include/ DESTINATION include/mpc_ros2_control)
install(FILES "${MPC_WORKSPACE_ROOT}/mpc-capi/include/mpc_capi.h"
  DESTINATION include/mpc_ros2_control)
install(TARGETS mpc_ros2_control mpc_ros2_control_rrbot_system
  EXPORT export_mpc_ros2_control
  ARCHIVE DESTINATION lib
  LIBRARY DESTINATION lib
  RUNTIME DESTINATION bin
)
install(DIRECTORY config launch DESTINATION share/mpc_ros2_control)

# ---------------------------------------------------------------- tests
# In the style of ros2_controllers' own: gmock, the plugin loaded through pluginlib by its
# exported name (so they run after `install`, as `colcon test` does), and a controller_manager
# with mock_components/GenericSystem from ros2_control_test_assets' robot.
if(BUILD_TESTING)
  find_package(ament_cmake_gmock REQUIRED)
  find_package(controller_manager REQUIRED)
  find_package(ros2_control_test_assets REQUIRED)

  set(MPC_TEST_DEFINITIONS
    "MPC_RRBOT_URDF=\"${MPC_WORKSPACE_ROOT}/rrbot/description/rrbot.urdf\""
    "MPC_RRBOT_CONTROLLERS_YAML=\"${CMAKE_CURRENT_SOURCE_DIR}/config/rrbot_controllers.yaml\""
  )
  # The RRBot plant the tests close the loop with (the hardware component's).
  set(MPC_TEST_INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/include")

  # The controller alone, as controller_manager drives it; it counts every heap operation of
  # its own thread (the test binary interposes malloc & co.), so it is a binary of its own.
  ament_add_gmock(test_mpc_controller
    test/test_mpc_controller.cpp
    test/counting_allocator.cpp
    test/log_capture.cpp
    TIMEOUT 300)
  target_compile_definitions(test_mpc_controller PRIVATE ${MPC_TEST_DEFINITIONS})
  target_include_directories(test_mpc_controller PRIVATE ${MPC_TEST_INCLUDES})
  # It also links the C ABI itself, to hold the plugin's refusals against the library's own
  # messages (the plugin's copy stays private to the plugin).
  add_dependencies(test_mpc_controller mpc_capi_cargo)
  target_link_libraries(test_mpc_controller
    mpc_capi pthread dl m
    controller_interface::controller_interface
    hardware_interface::hardware_interface
    pluginlib::pluginlib
    rclcpp::rclcpp
    rclcpp_lifecycle::rclcpp_lifecycle
    ${std_msgs_TARGETS}
    ${rcl_interfaces_TARGETS}
  )

  # Loaded by a real controller_manager (pluginlib, the parameter file, the switch).
  ament_add_gmock(test_load_mpc_controller test/test_load_mpc_controller.cpp TIMEOUT 300)
  target_compile_definitions(test_load_mpc_controller PRIVATE ${MPC_TEST_DEFINITIONS})
  target_link_libraries(test_load_mpc_controller
    controller_manager::controller_manager
    hardware_interface::hardware_interface
    pluginlib::pluginlib
    rclcpp::rclcpp
    ros2_control_test_assets::ros2_control_test_assets
  )

  # A controller_manager running read -> update -> write with the MPC on the simulated RRBot.
  ament_add_gmock(test_rrbot_loop test/test_rrbot_loop.cpp TIMEOUT 300)
  target_compile_definitions(test_rrbot_loop PRIVATE ${MPC_TEST_DEFINITIONS})
  target_link_libraries(test_rrbot_loop
    controller_manager::controller_manager
    hardware_interface::hardware_interface
    rclcpp::rclcpp
    ${std_msgs_TARGETS}
  )

  # The ~/follow_joint_trajectory action and ~/joint_trajectory topic, from an rclcpp_action
  # client, while the controller_manager loop runs the MPC on the simulated RRBot.
  ament_add_gmock(test_trajectory_action test/test_trajectory_action.cpp TIMEOUT 300)
  target_compile_definitions(test_trajectory_action PRIVATE ${MPC_TEST_DEFINITIONS})
  target_link_libraries(test_trajectory_action
    controller_manager::controller_manager
    hardware_interface::hardware_interface
    rclcpp::rclcpp
    rclcpp_action::rclcpp_action
    ${control_msgs_TARGETS}
    ${trajectory_msgs_TARGETS}
  )

  # The MPC against ros2_controllers' joint_trajectory_controller on the same trajectory, arm and
  # torque limits (.ci/build-ros2-jtc.sh builds it); without it the test is left out, unless
  # MPC_REQUIRE_JTC (CI) makes that an error.
  option(MPC_REQUIRE_JTC "Fail when joint_trajectory_controller is not found" OFF)
  if(MPC_REQUIRE_JTC)
    find_package(joint_trajectory_controller REQUIRED)
  else()
    find_package(joint_trajectory_controller QUIET)
  endif()
  if(joint_trajectory_controller_FOUND)
    ament_add_gmock(test_jtc_comparison test/test_jtc_comparison.cpp TIMEOUT 600)
    target_compile_definitions(test_jtc_comparison PRIVATE ${MPC_TEST_DEFINITIONS})
    target_include_directories(test_jtc_comparison PRIVATE ${MPC_TEST_INCLUDES})
    target_link_libraries(test_jtc_comparison
      mpc_ros2_control
      joint_trajectory_controller::joint_trajectory_controller
      controller_manager::controller_manager
      rclcpp_action::rclcpp_action
      ${control_msgs_TARGETS}
    )
  else()
    message(STATUS "joint_trajectory_controller not found: test_jtc_comparison is not built")
  endif()
  # The RRBot and the UR5 (along_plan) under controller_manager at 1 kHz against `rrbot sim`
  # and `mpc-sim sim` on the same scenarios (position RMS within 10 %), with update() timed and
  # its heap allocations counted; the CLIs built by cargo in the same test, in the Cargo target
  # above (debug). MPC_BENCH_SECONDS=20 makes it the measurement of docs/benchmarks.md.
  ament_add_gmock(test_cm_bench test/test_cm_bench.cpp test/counting_allocator.cpp
    TIMEOUT 900)
  target_compile_definitions(test_cm_bench PRIVATE ${MPC_TEST_DEFINITIONS}
    "MPC_CARGO=\"${CARGO_EXECUTABLE}\""
    "MPC_WORKSPACE=\"${MPC_WORKSPACE_ROOT}\""
    "MPC_CARGO_TARGET=\"${MPC_CARGO_TARGET_DIR}\""
    "MPC_UR5_CONTROLLERS_YAML=\"${CMAKE_CURRENT_SOURCE_DIR}/config/ur5_controllers.yaml\"")
  target_link_libraries(test_cm_bench
    controller_manager::controller_manager
    hardware_interface::hardware_interface
    rclcpp::rclcpp
    ${std_msgs_TARGETS}
  )

  # ros2_control_node itself (real time, wall clock) on the simulated RRBot, the MPC loaded,
  # configured and switched through controller_manager's services from rclpy.
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME test_rrbot_spawn
    COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/test/test_rrbot_spawn.py")
  set_tests_properties(test_rrbot_spawn PROPERTIES TIMEOUT 120 ENVIRONMENT
    "MPC_RRBOT_URDF=${MPC_WORKSPACE_ROOT}/rrbot/description/rrbot.urdf;MPC_RRBOT_CONTROLLERS_YAML=${CMAKE_CURRENT_SOURCE_DIR}/config/rrbot_controllers.yaml")
endif()

ament_export_targets(export_mpc_ros2_control HAS_LIBRARY_TARGET)
ament_export_dependencies(${THIS_PACKAGE_INCLUDE_DEPENDS})
ament_package()
