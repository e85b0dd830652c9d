#!/usr/bin/env bash
# Builds ros2_controllers' joint_trajectory_controller (and what it needs beyond the base build:
# angles, control_toolbox) from the source tarballs in ../shared/ros2-jazzy-src/, layered on the
# ROS 2 Jazzy prefix of .ci/build-ros2-jazzy.sh (built or reused first; its cache key is left
# alone). ros2/mpc_ros2_control compares its MPC with this controller when CMake finds it.
#
# Usage:
#   .ci/build-ros2-jtc.sh              build (or reuse) the prefix; progress on stderr and, last
#                                      on stdout, the path of its env.sh (which sources the base
#                                      env.sh first)
#   .ci/build-ros2-jtc.sh --print-env  only the path of env.sh (no build; the base must exist)
#
# Cached in ${MPC_ROS2_CACHE:-$HOME/.cache/rust-mpc}/jtc-<hash>/{install,env.sh}, keyed by a hash
# of this script, the base prefix's key and the three tarballs' names: a second run is seconds.
# The build tree (jtc-<hash>.build, one log per package) is removed on success; after a failure
# a rerun resumes at the package that failed.
#
# The helpers that run and time each package's CMake build are the base script's own (`timed`,
# `cmake_pkg`, `pkg`), read from it here rather than copied, so both build the same way.
#
# Environment: as .ci/build-ros2-jazzy.sh (MPC_ROS2_SRC, MPC_ROS2_CACHE, MPC_ROS2_JOBS).
set -euo pipefail

script="$(realpath "${BASH_SOURCE[0]}")"
repo="$(dirname "$(dirname "$script")")"
base_script="$repo/.ci/build-ros2-jazzy.sh"
src_dir="${MPC_ROS2_SRC:-$(dirname "$repo")/shared/ros2-jazzy-src}"
cache_root="${MPC_ROS2_CACHE:-$HOME/.cache/rust-mpc}"
jobs="${MPC_ROS2_JOBS:-2}"
tarballs=(angles-54ad72b0 control_toolbox-05de3c67 ros2_controllers-ed360c97)

log() { echo "[ros2-jtc] $*" >&2; }
die() { log "error: $*"; exit 1; }

if [ "${1:-}" = "--print-env" ]; then
  base_env="$(bash "$base_script" --print-env)"
else
  base_env="$(bash "$base_script")"
fi
base_key="$(basename "$(dirname "$base_env")")"
key="$( { cat "$script"; echo "$base_key"; printf '%s\n' "${tarballs[@]}"; } | sha256sum | cut -c1-16)"
prefix="$cache_root/jtc-$key"
env_file="$prefix/env.sh"
if [ "${1:-}" = "--print-env" ]; then echo "$env_file"; exit 0; fi

for t in "${tarballs[@]}"; do
  [ -f "$src_dir/$t.tar.gz" ] || die "no $t.tar.gz at $src_dir (set MPC_ROS2_SRC)"
done

mkdir -p "$cache_root"
exec 9>"$prefix.lock"
flock 9
if [ -f "$prefix/.complete" ]; then
  log "cached: $prefix"
  echo "$env_file"
  exit 0
fi

install="$prefix/install"
build="$prefix.build"
mkdir -p "$build" "$install"
times="$build/times.txt"
t_start=$SECONDS

# The base script's helpers, by name: each function's text from its definition to the first
# closing brace at the start of a line.
for fn in timed cmake_pkg pkg; do
  body="$(awk -v fn="$fn() {" 'index($0, fn) == 1 {on = 1} on {print} on && /}$/ && (/^}/ || index($0, fn) == 1) {exit}' "$base_script")"
  [ -n "$body" ] || die "$base_script defines no $fn()"
  eval "$body"
done

cat >"$env_file.tmp" <<EOF
# Source this: joint_trajectory_controller built by .ci/build-ros2-jtc.sh over the ROS 2 Jazzy
# prefix of .ci/build-ros2-jazzy.sh (sourced first).
source "$base_env"
export MPC_ROS2_JTC_PREFIX="$prefix"
export AMENT_PREFIX_PATH="$install:\$AMENT_PREFIX_PATH"
export CMAKE_PREFIX_PATH="$install:\$CMAKE_PREFIX_PATH"
export LD_LIBRARY_PATH="$install/lib:\$LD_LIBRARY_PATH"
EOF
mv "$env_file.tmp" "$env_file"
set +u
# shellcheck disable=SC1090
source "$env_file"
set -u
# What cmake_pkg uses of the base build: its Python and libpython.
py="$MPC_ROS2_PREFIX/venv/bin/python"
libpython="$MPC_ROS2_LIBPYTHON"

srcs() {
  rm -rf "$build/src"
  mkdir -p "$build/src"
  for t in "${tarballs[@]}"; do tar -xzf "$src_dir/$t.tar.gz" -C "$build/src"; done
  patch_control_toolbox "$build/src/control_toolbox/control_toolbox/CMakeLists.txt"
}

# control_toolbox: joint_trajectory_controller uses its PID (the control_toolbox library);
# its control filters need the `filters` and tf2 packages, which are not here, so they are left
# out of the build, the install and the exported dependencies.
patch_control_toolbox() {
  local f="$1"
  sed -i -e '/^# Build control filters/,/^# Install$/{/^# Install$/!d}' \
    -e '/^  low_pass_filter low_pass_filter_parameters$/d' \
    -e '/^  rate_limiter rate_limiter_parameters$/d' \
    -e '/^  exponential_filter exponential_filter_parameters gravity_compensation/d' \
    -e 's/ \${CONTROL_FILTERS_INCLUDE_DEPENDS}//' "$f"
  ! grep -q -e 'filters' -e 'tf2' "$f"
}
timed sources srcs

s="$build/src"
pkg angles "$s/angles/angles"
pkg control_toolbox "$s/control_toolbox/control_toolbox"
pkg joint_trajectory_controller "$s/ros2_controllers/joint_trajectory_controller"

cp "$times" "$prefix/build-times.txt"
echo "total $((SECONDS - t_start)) s" | tee -a "$prefix/build-times.txt" >&2
rm -rf "$build"
touch "$prefix/.complete"
log "done: $prefix ($(du -sh "$prefix" | cut -f1))"
echo "$env_file"
