#!/usr/bin/env bash
# Builds ros2/mpc_ros2_control against real ROS 2 Jazzy C++ as colcon would (CMake configure,
# build with its CMakeLists.txt running cargo for the mpc-capi staticlib, install), with every
# compiler warning an error, then runs its gmock tests with ctest from the installed package
# (pluginlib finds the plugin through the install's ament index, as after `colcon build`).
#
# ROS 2 Jazzy with ros2_controllers' joint_trajectory_controller comes from
# .ci/build-ros2-jtc.sh (over .ci/build-ros2-jazzy.sh; each built once per machine, then
# cached), unless MPC_ROS2_ENV names an env.sh (or any script setting AMENT_PREFIX_PATH & co.)
# to source. With joint_trajectory_controller in the environment the MPC-vs-JTC comparison test
# is built too; under CI=true it is required.
#
# Environment: MPC_ROS2_PLUGIN_BUILD (default target/ros2-plugin: build/ and install/),
# CARGO_TARGET_DIR (cargo's target for the staticlib; default: the build directory's own).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cd "$repo"

# example-robot-data (the UR5 of test_cm_bench) is installed for the system python3
# (scripts/test.sh); the ROS environment's Python does not see it, so name its robots here.
if [ -z "${EXAMPLE_ROBOT_DATA_ROBOTS:-}" ]; then
  robots="$(python3 -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])' 2>/dev/null)"
  robots="$robots/cmeel.prefix/share/example-robot-data/robots"
  if [ -d "$robots" ]; then export EXAMPLE_ROBOT_DATA_ROBOTS="$robots"; fi
fi

t0=$SECONDS
if [ -n "${MPC_ROS2_ENV:-}" ]; then
  env_file="$MPC_ROS2_ENV"
else
  env_file="$(bash .ci/build-ros2-jtc.sh)"
fi
echo "-- ROS 2 Jazzy: $env_file ($((SECONDS - t0)) s)"
# A distribution's setup.bash reads unset variables.
set +u
# shellcheck disable=SC1090
source "$env_file"
set -u

work="${MPC_ROS2_PLUGIN_BUILD:-$repo/target/ros2-plugin}"
build="$work/build"
install="$work/install"
cargo_args=()
if [ -n "${CARGO_TARGET_DIR:-}" ]; then cargo_args=(-DMPC_CARGO_TARGET_DIR="$CARGO_TARGET_DIR"); fi
# With the PyPI wheels, librcl loads the message packages' Python typesupport, which needs
# libpython's symbols in the process (a distribution's ROS does not need this).
link_flags=""
if [ -n "${MPC_ROS2_LIBPYTHON:-}" ]; then
  link_flags="-Wl,--no-as-needed $MPC_ROS2_LIBPYTHON -Wl,--as-needed"
fi

t1=$SECONDS
cmake -S ros2/mpc_ros2_control -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=ON \
  -DCMAKE_INSTALL_PREFIX="$install" \
  -DCMAKE_COMPILE_WARNING_AS_ERROR=ON \
  -DCMAKE_EXE_LINKER_FLAGS="$link_flags" \
  -DMPC_REQUIRE_JTC="$([ "${CI:-}" = true ] && echo ON || echo OFF)" \
  "${cargo_args[@]}"
nice -n 10 cmake --build "$build" -j "${MPC_ROS2_JOBS:-2}"
cmake --install "$build" >/dev/null
echo "-- plugin and tests built and installed ($((SECONDS - t1)) s)"

# What `colcon test` sees after sourcing install/setup.bash.
export AMENT_PREFIX_PATH="$install:$AMENT_PREFIX_PATH"
export LD_LIBRARY_PATH="$install/lib:$LD_LIBRARY_PATH"
# Keep the tests' DDS traffic on this machine and apart from other runs on it.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((RANDOM % 100 + 1))}"
t2=$SECONDS
ctest --test-dir "$build" --output-on-failure
echo "-- plugin tests ran ($((SECONDS - t2)) s); the whole step $((SECONDS - t0)) s"
