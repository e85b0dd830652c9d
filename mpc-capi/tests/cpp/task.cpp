// Task space through the C ABI, as a C++ ros2_control plugin would use it: a URDF frame's
// pose tracked along the plan (mpc_set_task), one pose (mpc_task_write_pose) or a path of one
// per stage (mpc_task_write_path) through a task writer:
//
// - every refusal with its status and a message naming the argument (a task without a URDF,
//   a null or unknown frame, a bad weight, an output cost of the caller's, poses before
//   configure or without a task, null arrays, wrong lengths, NaN, non-unit quaternions);
// - a path of N equal poses commands what the pose commands, bit for bit;
// - a second configure (after cleanup) keeps the task;
// - the closed loop on the URDF's simulated arm (mpc_plant_step, four RK4 sub-steps per
//   period) with the target pose from the first cycle: every cycle's state and command
//   printed as the bits of each double (`T x0 x1 … | u0 …`, 16 hex digits each), which
//   tests/cpp_task.rs compares with the Rust controller's, and no heap operation in any
//   mpc_update.
//
// Usage: task ROBOT.urdf CONFIG.yaml FRAME WP,WO Q0a,Q0b X,Y,Z,W,QX,QY,QZ STEPS PERIOD

#include "checks.hpp"
#include "counting_alloc.hpp"
#include "mpc_capi.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {
using checks::check;
using checks::g_checks;
using checks::g_failures;
using checks::read_file;

std::string g_urdf, g_yaml, g_frame;
double g_weights[2], g_q0[2], g_pose[7], g_period;

std::vector<double> values(const char *csv) {
  std::vector<double> v;
  std::string s(csv);
  size_t at = 0;
  while (at <= s.size()) {
    size_t end = s.find(',', at);
    if (end == std::string::npos) end = s.size();
    v.push_back(std::stod(s.substr(at, end - at)));
    at = end + 1;
  }
  return v;
}

bool has(const char *err, const char *what) { return std::strstr(err, what) != nullptr; }

// Through a writer made for the call (a plugin keeps one for its subscriber's thread).
MpcStatus set_pose(MpcHandle *mpc, const double *p, const double *q, char *err, size_t len) {
  MpcTaskWriter *w = mpc_task_writer_new(mpc);
  const MpcStatus s = mpc_task_write_pose(w, p, q, err, len);
  mpc_task_writer_free(w);
  return s;
}
MpcStatus set_path(MpcHandle *mpc, const double *p, size_t p_len, const double *q, size_t q_len, char *err, size_t len) {
  MpcTaskWriter *w = mpc_task_writer_new(mpc);
  const MpcStatus s = mpc_task_write_path(w, p, p_len, q, q_len, err, len);
  mpc_task_writer_free(w);
  return s;
}

// Created from the configuration, model from the URDF at q0, period set; the task when `task`.
MpcHandle *created(const std::string &yaml, bool task) {
  char err[512] = {0};
  MpcHandle *mpc = mpc_create(yaml.c_str(), nullptr, err, sizeof err);
  check(mpc != nullptr, std::string("create: ") + err);
  if (mpc == nullptr) return nullptr;
  check(mpc_set_model_urdf(mpc, g_urdf.c_str(), g_q0, 2, err, sizeof err) == MPC_STATUS_OK, std::string("urdf: ") + err);
  check(mpc_set_expected_period(mpc, g_period, err, sizeof err) == MPC_STATUS_OK, "period");
  if (task) {
    const double wp[3] = {g_weights[0], g_weights[0], g_weights[0]};
    const double wo[3] = {g_weights[1], g_weights[1], g_weights[1]};
    check(mpc_set_task(mpc, g_frame.c_str(), wp, wo, err, sizeof err) == MPC_STATUS_OK, std::string("set_task: ") + err);
  }
  return mpc;
}

// Configured and active at q0 at rest, the command all zero.
MpcHandle *active(double x[4]) {
  char err[512] = {0};
  MpcHandle *mpc = created(g_yaml, true);
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, std::string("configure: ") + err);
  x[0] = g_q0[0], x[1] = 0, x[2] = g_q0[1], x[3] = 0;
  check(mpc_on_activate(mpc, x, 4, nullptr, 0, err, sizeof err) == MPC_STATUS_OK, std::string("activate: ") + err);
  return mpc;
}

void check_setup_refusals() {
  char err[512];
  MpcHandle *bare = mpc_create(g_yaml.c_str(), nullptr, err, sizeof err);
  check(mpc_set_task(bare, "tool_link", nullptr, nullptr, err, sizeof err) == MPC_STATUS_CONFIG &&
            has(err, "mpc_set_model_urdf"),
        std::string("a task without a URDF is refused: ") + err);
  mpc_destroy(bare);
  MpcHandle *mpc = created(g_yaml, false);
  check(mpc_set_task(mpc, nullptr, nullptr, nullptr, err, sizeof err) == MPC_STATUS_INVALID_ARGUMENT && has(err, "frame"),
        std::string("a null frame: ") + err);
  check(mpc_set_task(mpc, "no_such_link", nullptr, nullptr, err, sizeof err) == MPC_STATUS_REFUSED && has(err, "frame"),
        std::string("an unknown frame is refused naming it: ") + err);
  const double negative[3] = {1.0, -1.0, 1.0}, nan[3] = {NAN, 1.0, 1.0};
  check(mpc_set_task(mpc, g_frame.c_str(), negative, nullptr, err, sizeof err) == MPC_STATUS_REFUSED &&
            has(err, "position_weight[1]"),
        std::string("a negative weight names its axis: ") + err);
  check(mpc_set_task(mpc, g_frame.c_str(), nullptr, nan, err, sizeof err) == MPC_STATUS_REFUSED &&
            has(err, "orientation_weight[0]"),
        std::string("a NaN weight names its axis: ") + err);
  const double p[3] = {0, 0, 1}, q[4] = {1, 0, 0, 0};
  check(set_pose(mpc, p, q, err, sizeof err) == MPC_STATUS_WRONG_STATE && has(err, "no task configured"),
        std::string("a pose before configure: ") + err);
  check(mpc_task_writer_new(nullptr) == nullptr, "no writer for a null handle");
  check(mpc_task_write_pose(nullptr, p, q, err, sizeof err) == MPC_STATUS_INVALID_ARGUMENT && has(err, "writer is null"),
        std::string("a null writer: ") + err);
  // Configured without a task: poses are refused, and a task only while unconfigured.
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, std::string("configure: ") + err);
  check(set_pose(mpc, p, q, err, sizeof err) == MPC_STATUS_WRONG_STATE && has(err, "no task configured"),
        std::string("a pose without a task: ") + err);
  check(mpc_set_task(mpc, g_frame.c_str(), nullptr, nullptr, err, sizeof err) == MPC_STATUS_WRONG_STATE,
        "set_task while configured");
  mpc_destroy(mpc);
  // An output cost of the caller's is refused at configure, naming it.
  MpcHandle *mine = created(g_yaml + "W_diag: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n", true);
  check(mpc_on_configure(mine, err, sizeof err) == MPC_STATUS_CONFIG && has(err, "W_diag"),
        std::string("the caller's W_diag is refused: ") + err);
  check(mpc_state(mine) == MPC_LIFECYCLE_STATE_UNCONFIGURED, "and the controller stays unconfigured");
  mpc_destroy(mine);
}

void check_pose_refusals() {
  char err[512];
  double x[4];
  MpcHandle *mpc = active(x);
  const double p[3] = {0, 0.1, 1.9}, q[4] = {1, 0, 0, 0}, long_q[4] = {1, 1, 0, 0}, nan_p[3] = {0, NAN, 1};
  check(set_pose(mpc, nullptr, q, err, sizeof err) == MPC_STATUS_INVALID_ARGUMENT && has(err, "position is null"),
        std::string("a null position: ") + err);
  check(set_pose(mpc, p, nullptr, err, sizeof err) == MPC_STATUS_INVALID_ARGUMENT && has(err, "quaternion is null"),
        std::string("a null quaternion: ") + err);
  check(set_pose(mpc, p, long_q, err, sizeof err) == MPC_STATUS_REFUSED && has(err, "`quaternion` must be a unit"),
        std::string("a non-unit quaternion: ") + err);
  check(set_pose(mpc, nan_p, q, err, sizeof err) == MPC_STATUS_REFUSED && has(err, "`position[1]`"),
        std::string("a NaN position names its entry: ") + err);
  size_t n = 0, per_step = 0;
  MpcReferenceWriter *w = mpc_reference_writer_new(mpc);
  check(mpc_reference_dims(w, &per_step, &n) == MPC_STATUS_OK && n == 20, "the horizon");
  mpc_reference_writer_free(w);
  std::vector<double> ps(3 * n), qs(4 * n);
  for (size_t k = 0; k < n; ++k) std::memcpy(&ps[3 * k], p, sizeof p), std::memcpy(&qs[4 * k], q, sizeof q);
  check(set_path(mpc, ps.data(), 3 * n - 3, qs.data(), 4 * n, err, sizeof err) == MPC_STATUS_INVALID_ARGUMENT &&
            has(err, "positions must hold 60 values"),
        std::string("a path of the wrong length: ") + err);
  check(set_path(mpc, ps.data(), 3 * n, nullptr, 4 * n, err, sizeof err) == MPC_STATUS_INVALID_ARGUMENT &&
            has(err, "quaternions is null"),
        std::string("a null path array: ") + err);
  qs[4 * 3 + 1] = 1.0;
  check(set_path(mpc, ps.data(), 3 * n, qs.data(), 4 * n, err, sizeof err) == MPC_STATUS_REFUSED &&
            has(err, "quaternions[3]"),
        std::string("a non-unit quaternion of the path names its pose: ") + err);
  qs[4 * 3 + 1] = 0.0;
  check(set_path(mpc, ps.data(), 3 * n, qs.data(), 4 * n, err, sizeof err) == MPC_STATUS_OK,
        std::string("the path: ") + err);
  mpc_destroy(mpc);
}

// A path of N copies of the target commands what the target pose commands, bit for bit; and a
// second configure keeps the task.
void check_path_equals_pose() {
  char err[512];
  double x[4], y[4];
  MpcHandle *one = active(x), *path = active(y);
  std::vector<double> ps, qs;
  for (int k = 0; k < 20; ++k) {
    ps.insert(ps.end(), g_pose, g_pose + 3);
    qs.insert(qs.end(), g_pose + 3, g_pose + 7);
  }
  check(set_pose(one, g_pose, g_pose + 3, err, sizeof err) == MPC_STATUS_OK, std::string("pose: ") + err);
  check(set_path(path, ps.data(), ps.size(), qs.data(), qs.size(), err, sizeof err) == MPC_STATUS_OK,
        std::string("path: ") + err);
  bool same = true;
  for (int k = 0; k < 3; ++k) {
    double u[2], v[2];
    mpc_update(one, k * g_period, g_period, x, 4, u, 2);
    mpc_update(path, k * g_period, g_period, y, 4, v, 2);
    same = same && std::memcmp(u, v, sizeof u) == 0;
  }
  check(same, "a path of N equal poses commands what the pose commands");
  check(mpc_on_deactivate(path, err, sizeof err) == MPC_STATUS_OK && mpc_on_cleanup(path, err, sizeof err) == MPC_STATUS_OK &&
            mpc_on_configure(path, err, sizeof err) == MPC_STATUS_OK,
        std::string("a second configure keeps the task (its own parameters recognised): ") + err);
  mpc_destroy(one);
  mpc_destroy(path);
}

void print_bits(const double *v, int n) {
  for (int i = 0; i < n; ++i) {
    std::uint64_t bits;
    std::memcpy(&bits, &v[i], sizeof bits);
    std::printf(" %016llx", static_cast<unsigned long long>(bits));
  }
}

// The closed loop whose trace tests/cpp_task.rs compares with the Rust controller's.
void trace(int steps) {
  char err[512];
  MpcHandle *mpc = created(g_yaml, true);
  MpcTaskWriter *writer = mpc_task_writer_new(mpc);  // made before configure, valid after it
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, std::string("configure: ") + err);
  double x[4] = {g_q0[0], 0, g_q0[1], 0};
  check(mpc_on_activate(mpc, x, 4, nullptr, 0, err, sizeof err) == MPC_STATUS_OK, std::string("activate: ") + err);
  MpcPlant *plant = mpc_plant_create(g_urdf.c_str(), err, sizeof err);
  check(plant != nullptr, std::string("plant: ") + err);
  check(mpc_task_write_pose(writer, g_pose, g_pose + 3, err, sizeof err) == MPC_STATUS_OK, std::string("target: ") + err);
  // Refused while active: the pose just written stays (the trace would follow the start
  // pose instead, and differ from the Rust controller's).
  check(mpc_on_activate(mpc, x, 4, nullptr, 0, err, sizeof err) == MPC_STATUS_WRONG_STATE, "a second activate is refused");
  long heap_ops = 0;
  bool ok = true;
  double u[2] = {0, 0};
  for (int k = 0; k < steps && plant != nullptr; ++k) {
    MpcStatus s = MPC_STATUS_OK;
    const auto counted = counting_alloc::count([&] { s = mpc_update(mpc, k * g_period, g_period, x, 4, u, 2); });
    heap_ops += counted.allocs + counted.frees;
    ok = ok && s == MPC_STATUS_OK;
    std::printf("T");
    print_bits(x, 4);
    std::printf(" |");
    print_bits(u, 2);
    std::printf("\n");
    for (int i = 0; i < 4; ++i) ok = ok && mpc_plant_step(plant, x, 4, u, 2, g_period / 4.0) == MPC_STATUS_OK;
  }
  std::printf("task trace: %d cycles, %ld heap ops in mpc_update\n", steps, heap_ops);
  check(ok, "every update and plant step OK");
  check(heap_ops == 0, "no heap operation in any mpc_update with a task");
  mpc_plant_destroy(plant);
  mpc_task_writer_free(writer);
  mpc_destroy(mpc);
}
}  // namespace

int main(int argc, char **argv) {
  if (argc != 9) {
    std::fprintf(stderr, "usage: %s ROBOT.urdf CONFIG.yaml FRAME WP,WO Q0 POSE STEPS PERIOD\n", argv[0]);
    return 2;
  }
  g_urdf = read_file(argv[1]);
  g_yaml = read_file(argv[2]);
  g_frame = argv[3];
  const auto w = values(argv[4]), q0 = values(argv[5]), pose = values(argv[6]);
  if (w.size() != 2 || q0.size() != 2 || pose.size() != 7) {
    std::fprintf(stderr, "WP,WO: 2 values, Q0: 2, POSE: 7\n");
    return 2;
  }
  std::copy(w.begin(), w.end(), g_weights);
  std::copy(q0.begin(), q0.end(), g_q0);
  std::copy(pose.begin(), pose.end(), g_pose);
  g_period = std::stod(argv[8]);
  check_setup_refusals();
  check_pose_refusals();
  check_path_equals_pose();
  trace(std::stoi(argv[7]));
  std::printf("C ABI task checks: %d ok, %d failed\n", g_checks - g_failures, g_failures);
  return g_failures == 0 ? 0 : 1;
}
