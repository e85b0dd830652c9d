// What the Rust controller offers beyond a fixed setpoint, driven through the C ABI on the
// nonlinear RRBot plant at 1 kHz (dt = 10 ms), as a C++ ros2_control plugin would:
//
// - prediction_model: fixed | at_state | along_plan from the URDF (mpc_set_model_urdf):
//   moving both joints half a radian, along_plan tracks better than the model fixed at q0,
//   and its preparation runs after the command (preparation_time_us);
// - the state estimator (estimator: kalman, configured through the parameter client): a
//   constant external torque leaves no steady offset, mpc_estimate_copy reads the
//   disturbance back, its noise is retuned live;
// - every reference kind: a setpoint, an N-step preview, output references (C_data), joint
//   trajectories by joint name (mpc_trajectory_set) with their refusals' codes, a goal's
//   path/goal tolerances and goal_time_tolerance (mpc_trajectory_set_with_tolerances: each
//   result code reached, each malformed tolerance refused), and the feedback's
//   desired/actual/error arrays (mpc_trajectory_feedback_copy, allocation-free);
//
// - the simulated arm from the URDF (mpc_plant_*) against the hand-written RRBot plant;
//
// and no heap operation in any mpc_update or mpc_plant_step, counted on the C side
// (counting_alloc.hpp).
//
// Usage: parity ROBOT.urdf

#include "checks.hpp"
#include "counting_alloc.hpp"
#include "mpc_capi.h"
#include "mpc_ros2_control/rrbot_plant.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace {
using checks::check;
using checks::g_checks;
using checks::g_failures;
using checks::read_file;

constexpr double kPeriod = 0.001;  // 1 kHz, as controller_manager's update_rate
std::string g_urdf;

// The RRBot with effort room to hold it half a radian away from upright.
std::string yaml(const std::string &extra) {
  return "joints: [joint1, joint2]\n"
         "prediction_horizon: 20\n"
         "dt: 0.01\n"
         "R_diag: [0.0001, 0.0001]\n"
         "input_lower: [-40.0, -40.0]\n"
         "input_upper: [40.0, 40.0]\n"
         "solver: riccati\n" +
         extra;
}
const std::string kStateWeights = "Q_diag: [1000.0, 10.0, 1000.0, 10.0]\nterminal_cost: dare\n";

// Created, model from the URDF (linearised at q = 0), period 1 ms, configured.
MpcHandle *configured(const std::string &params, const std::string &what) {
  char err[512] = {0};
  MpcHandle *mpc = mpc_create(params.c_str(), nullptr, err, sizeof err);
  check(mpc != nullptr, what + ": create: " + err);
  if (mpc == nullptr) return nullptr;
  check(mpc_set_model_urdf(mpc, g_urdf.c_str(), nullptr, 0, err, sizeof err) == MPC_STATUS_OK,
        what + ": model from the URDF: " + err);
  check(mpc_set_expected_period(mpc, kPeriod, err, sizeof err) == MPC_STATUS_OK, what + ": period");
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, what + ": configure: " + err);
  return mpc;
}

// A closed-loop run's figures.
struct Run {
  double rms = 0;            // position error against `target(t)`, over every cycle
  double settled_rms = 0;    // the same over the second half of the run
  double final_error = 0;    // max |q - target| at the end
  long heap_ops = 0;         // in mpc_update calls
  double max_preparation_us = 0;
  bool all_ok = true;
  double x[4] = {0, 0, 0, 0};
};

size_t field_index(MpcHandle *mpc, const char *name) {
  char field[64];
  for (size_t i = 0; i < mpc_diagnostics_len(mpc); ++i) {
    if (mpc_diagnostics_field_name(mpc, i, field, sizeof field, nullptr) == MPC_STATUS_OK &&
        std::strcmp(field, name) == 0)
      return i;
  }
  return static_cast<size_t>(-1);
}

// Activates at rest upright and runs `cycles` cycles; `before(k)` runs before cycle k's update
// (references, retunes); the plant gets the command plus `torque`. `target(t, q)` writes the
// positions the error is measured against.
Run closed_loop(MpcHandle *mpc, int cycles, const std::function<void(int)> &before,
                const std::function<void(double, double *)> &target, const double torque[2]) {
  Run run;
  char err[512];
  double u[2] = {0, 0};
  check(mpc_on_activate(mpc, run.x, 4, u, 2, err, sizeof err) == MPC_STATUS_OK, std::string("activate: ") + err);
  const size_t prep = field_index(mpc, "preparation_time_us");
  std::vector<double> diag(mpc_diagnostics_len(mpc));
  double sum = 0, settled = 0;
  for (int k = 0; k < cycles; ++k) {
    before(k);
    const double t = k * kPeriod;
    MpcStatus s = MPC_STATUS_OK;
    const auto counted = counting_alloc::count([&] { s = mpc_update(mpc, t, kPeriod, run.x, 4, u, 2); });
    run.heap_ops += counted.allocs + counted.frees;
    run.all_ok = run.all_ok && s == MPC_STATUS_OK && std::isfinite(u[0]) && std::isfinite(u[1]);
    mpc_diagnostics_copy(mpc, diag.data(), diag.size());
    if (prep < diag.size()) run.max_preparation_us = std::fmax(run.max_preparation_us, diag[prep]);
    const double applied[2] = {u[0] + torque[0], u[1] + torque[1]};
    Rrbot::step(run.x, applied, kPeriod);
    double q[2];
    target(t + kPeriod, q);
    const double e1 = run.x[0] - q[0], e2 = run.x[2] - q[1];
    sum += e1 * e1 + e2 * e2;
    if (2 * k >= cycles) settled += e1 * e1 + e2 * e2;
    run.final_error = std::fmax(std::fabs(e1), std::fabs(e2));
  }
  run.rms = std::sqrt(sum / (2.0 * cycles));
  run.settled_rms = std::sqrt(settled / (2.0 * (cycles - cycles / 2)));
  check(mpc_on_deactivate(mpc, err, sizeof err) == MPC_STATUS_OK, "deactivate");
  return run;
}

const double kNoTorque[2] = {0, 0};

// ---------------------------------------------------------------- the model source

// A URDF removed after a configure takes its model and linearizer with it: the next configure
// has no model (refused naming A_data) instead of silently running the old URDF's.
void check_model_removed() {
  char err[512] = {0};
  MpcHandle *mpc = configured(yaml(kStateWeights + "prediction_model: along_plan\n"), "removed URDF");
  if (mpc == nullptr) return;
  check(mpc_on_cleanup(mpc, err, sizeof err) == MPC_STATUS_OK, std::string("cleanup: ") + err);
  check(mpc_set_model_urdf(mpc, nullptr, nullptr, 0, err, sizeof err) == MPC_STATUS_OK, "remove the URDF");
  err[0] = 0;
  check(mpc_on_configure(mpc, err, sizeof err) != MPC_STATUS_OK && std::strstr(err, "A_data") != nullptr,
        std::string("configure without a model is refused naming A_data: ") + err);
  check(mpc_set_model_urdf(mpc, g_urdf.c_str(), nullptr, 0, err, sizeof err) == MPC_STATUS_OK, "the URDF again");
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, std::string("configure with it again: ") + err);
  mpc_destroy(mpc);
}

// ---------------------------------------------------------------- the prediction model

Run half_radian(const char *kind) {
  MpcHandle *mpc = configured(yaml(kStateWeights + "prediction_model: " + kind + "\n"), kind);
  MpcReferenceWriter *ref = mpc_reference_writer_new(mpc);
  const double r[4] = {0.5, 0.0, 0.5, 0.0};
  Run run = closed_loop(
      mpc, 2000,
      [&](int k) {
        if (k == 0) check(mpc_reference_write(ref, r, 4, nullptr, 0) == MPC_STATUS_OK, "setpoint");
      },
      [](double, double *q) { q[0] = 0.5, q[1] = 0.5; }, kNoTorque);
  mpc_reference_writer_free(ref);
  mpc_destroy(mpc);
  std::printf("prediction_model %-10s: RMS %.5f rad (second half %.6f), final error %.6f rad, %ld heap ops\n", kind,
              run.rms, run.settled_rms, run.final_error, run.heap_ops);
  return run;
}

void check_prediction_models() {
  const Run fixed = half_radian("fixed");
  const Run at_state = half_radian("at_state");
  const Run along_plan = half_radian("along_plan");
  for (const Run *r : {&fixed, &at_state, &along_plan}) {
    check(r->all_ok, "every update OK with finite commands");
    check(r->heap_ops == 0, "no heap operation in any update (C side counted)");
  }
  check(along_plan.final_error < 0.5 * fixed.final_error,
        "along_plan ends nearer the setpoint than the model fixed at q0");
  check(along_plan.rms < fixed.rms, "along_plan tracks with a smaller RMS than the model fixed at q0");
  check(along_plan.settled_rms < 0.5 * fixed.settled_rms,
        "along_plan's RMS over the second half is under half the fixed model's");
  check(at_state.final_error < 0.5 * fixed.final_error, "at_state ends nearer the setpoint than fixed");
  check(along_plan.final_error < 1e-3, "along_plan reaches the setpoint within 1 mrad");
  check(along_plan.max_preparation_us > 0 && fixed.max_preparation_us == 0,
        "along_plan prepares after the command, fixed does not");

  char err[512];
  MpcHandle *mpc = mpc_create(yaml(kStateWeights + "prediction_model: sideways\n").c_str(), nullptr, err, sizeof err);
  check(mpc_set_model_urdf(mpc, g_urdf.c_str(), nullptr, 0, err, sizeof err) == MPC_STATUS_OK, "urdf");
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_CONFIG && std::strstr(err, "prediction_model"),
        std::string("an unknown prediction_model is refused naming it: ") + err);
  mpc_destroy(mpc);
}

// ---------------------------------------------------------------- the estimator

Run hold_against_torque(const char *estimator, MpcParameters **keep_params, MpcHandle **keep) {
  char err[512];
  MpcHandle *mpc = mpc_create(yaml(kStateWeights).c_str(), nullptr, err, sizeof err);
  MpcParameters *params = mpc_parameters_new(mpc);
  const char *value[1] = {estimator};
  check(mpc_param_set_string(params, "estimator", value, 1, false, err, sizeof err) == MPC_STATUS_OK,
        std::string("estimator set through the parameter client: ") + err);
  const char *input[1] = {"input"};
  check(mpc_param_set_string(params, "disturbance", input, 1, false, err, sizeof err) == MPC_STATUS_OK,
        std::string("disturbance: input: ") + err);
  check(mpc_set_model_urdf(mpc, g_urdf.c_str(), nullptr, 0, err, sizeof err) == MPC_STATUS_OK, "urdf");
  check(mpc_set_expected_period(mpc, kPeriod, err, sizeof err) == MPC_STATUS_OK, "period");
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, std::string("configure: ") + err);
  const double torque[2] = {1.0, -0.5};
  Run run = closed_loop(
      mpc, 3000,
      [&](int k) {
        if (k != 1500 || std::strcmp(estimator, "kalman") != 0) return;
        const double noise[2] = {1e-3, 1e-3};
        check(mpc_param_set_double_array(params, "estimator_disturbance_noise", noise, 2, err, sizeof err) ==
                  MPC_STATUS_OK,
              std::string("live retune of the disturbance noise: ") + err);
        const double bad[2] = {0.0, 1e-3};
        check(mpc_param_set_double_array(params, "estimator_disturbance_noise", bad, 2, err, sizeof err) != MPC_STATUS_OK &&
                  std::strstr(err, "estimator_disturbance_noise") != nullptr,
              std::string("a noise out of range is refused naming it: ") + err);
        check(mpc_param_set_double_array(params, "estimator_disturbance_noise", noise, 1, err, sizeof err) != MPC_STATUS_OK,
              std::string("a noise of the wrong length is refused: ") + err);
      },
      [](double, double *q) { q[0] = 0, q[1] = 0; }, torque);
  std::printf("estimator %-6s against (1.0, -0.5) N m: final error %.6f rad, %ld heap ops\n", estimator,
              run.final_error, run.heap_ops);
  *keep_params = params;
  *keep = mpc;
  return run;
}

void check_estimator() {
  MpcParameters *params_none, *params_kalman;
  MpcHandle *none, *kalman;
  const Run plain = hold_against_torque("none", &params_none, &none);
  const Run offset_free = hold_against_torque("kalman", &params_kalman, &kalman);
  check(plain.all_ok && offset_free.all_ok, "every update OK");
  check(plain.heap_ops == 0 && offset_free.heap_ops == 0, "no heap operation in any update (C side counted)");
  check(plain.final_error > 1e-4, "without the estimator the torque leaves an offset");
  check(offset_free.final_error < 1e-5, "with the Kalman estimator no steady offset is left");

  double x_hat[4], d_hat[2];
  MpcStatus s = MPC_STATUS_OK;
  const auto counted = counting_alloc::count([&] { s = mpc_estimate_copy(kalman, x_hat, 4, d_hat, 2); });
  check(s == MPC_STATUS_OK && counted.allocs == 0, "the estimate is read without a heap operation");
  std::printf("estimated disturbance (%.4f, %.4f) N m, estimated q (%.5f, %.5f)\n", d_hat[0], d_hat[1], x_hat[0],
              x_hat[2]);
  check(std::fabs(d_hat[0] - 1.0) < 0.02 && std::fabs(d_hat[1] + 0.5) < 0.02,
        "the estimated disturbance is the applied torque");
  check(std::fabs(x_hat[0]) < 1e-3 && std::fabs(x_hat[2]) < 1e-3, "the estimated state is at the setpoint");
  check(mpc_estimate_copy(kalman, x_hat, 3, nullptr, 0) == MPC_STATUS_BUFFER_TOO_SMALL, "a short state array");
  check(mpc_estimate_copy(kalman, nullptr, 0, d_hat, 2) == MPC_STATUS_OK, "the disturbance alone");
  check(mpc_estimate_copy(none, x_hat, 4, d_hat, 2) == MPC_STATUS_NOT_FOUND, "no estimate without an estimator");
  double noise[4];
  size_t len = 0;
  check(mpc_param_get_double_array(params_kalman, "estimator_disturbance_noise", noise, 4, &len) == MPC_STATUS_OK &&
            len == 2 && noise[0] == 1e-3,
        "the retuned noise reads back");
  for (MpcParameters *p : {params_none, params_kalman}) mpc_parameters_free(p);
  for (MpcHandle *h : {none, kalman}) mpc_destroy(h);
}

// ---------------------------------------------------------------- references

// A sine on both joints, and its velocity.
void sine(double t, double *q, double *qd) {
  const double w = 2 * M_PI * 0.5;
  q[0] = 0.2 * std::sin(w * t), q[1] = -0.2 * std::sin(w * t);
  if (qd != nullptr) qd[0] = 0.2 * w * std::cos(w * t), qd[1] = -0.2 * w * std::cos(w * t);
}

void state_at(double t, double *r) {
  double q[2], qd[2];
  sine(t, q, qd);
  r[0] = q[0], r[1] = qd[0], r[2] = q[1], r[3] = qd[1];
}

Run follow_sine(bool preview) {
  MpcHandle *mpc = configured(yaml(kStateWeights + "prediction_model: along_plan\n"), "sine");
  MpcReferenceWriter *ref = mpc_reference_writer_new(mpc);
  size_t per_step = 0, horizon = 0;
  check(mpc_reference_dims(ref, &per_step, &horizon) == MPC_STATUS_OK && per_step == 4 && horizon == 20,
        "reference dims: 4 per step, 20 steps");
  std::vector<double> r(per_step * horizon);
  Run run = closed_loop(
      mpc, 3000,
      [&](int k) {
        if (k % 10 != 0) return;  // a new reference every 10 ms, as a planner would send it
        const double t = k * kPeriod;
        for (size_t j = 0; j < (preview ? horizon : 1); ++j) state_at(t + kPeriod + 0.01 * j, &r[4 * j]);
        check(mpc_reference_write(ref, r.data(), preview ? r.size() : 4, nullptr, 0) == MPC_STATUS_OK, "reference");
      },
      [](double t, double *q) { sine(t, q, nullptr); }, kNoTorque);
  std::printf("sine, %-8s: RMS %.5f rad, %ld heap ops\n", preview ? "preview" : "setpoint", run.rms, run.heap_ops);
  char err[512];
  check(mpc_reference_write(ref, r.data(), 2 * 4, err, sizeof err) == MPC_STATUS_REFUSED && std::strstr(err, "80"),
        std::string("a reference neither nx nor N*nx long is refused: ") + err);
  mpc_reference_writer_free(ref);
  mpc_destroy(mpc);
  return run;
}

// The same setpoint as nx values or repeated over the horizon: the same commands, bit for bit.
void check_preview_of_a_setpoint() {
  MpcHandle *a = configured(yaml(kStateWeights), "setpoint");
  MpcHandle *b = configured(yaml(kStateWeights), "preview");
  MpcReferenceWriter *ra = mpc_reference_writer_new(a), *rb = mpc_reference_writer_new(b);
  char err[512];
  double xa[4] = {0, 0, 0, 0}, xb[4] = {0, 0, 0, 0}, ua[2] = {0, 0}, ub[2] = {0, 0};
  mpc_on_activate(a, xa, 4, ua, 2, err, sizeof err);
  mpc_on_activate(b, xb, 4, ub, 2, err, sizeof err);
  const double r[4] = {0.05, 0.0, -0.05, 0.0};
  std::vector<double> repeated(80);
  for (size_t i = 0; i < repeated.size(); ++i) repeated[i] = r[i % 4];
  check(mpc_reference_write(ra, r, 4, nullptr, 0) == MPC_STATUS_OK, "setpoint");
  check(mpc_reference_write(rb, repeated.data(), repeated.size(), nullptr, 0) == MPC_STATUS_OK, "preview");
  bool same = true;
  for (int k = 0; k < 500; ++k) {
    mpc_update(a, k * kPeriod, kPeriod, xa, 4, ua, 2);
    mpc_update(b, k * kPeriod, kPeriod, xb, 4, ub, 2);
    same = same && std::memcmp(ua, ub, sizeof ua) == 0;
    Rrbot::step(xa, ua, kPeriod);
    Rrbot::step(xb, ub, kPeriod);
  }
  check(same, "a setpoint repeated over the horizon gives the setpoint's commands bit for bit");
  mpc_reference_writer_free(ra);
  mpc_reference_writer_free(rb);
  mpc_destroy(a);
  mpc_destroy(b);
}

void check_output_references() {
  // Outputs: the two joint positions; the state weight keeps only the velocities damped.
  MpcHandle *mpc = configured(yaml("Q_diag: [0.0, 10.0, 0.0, 10.0]\n"
                                   "C_data: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]\n"
                                   "W_diag: [1000.0, 1000.0]\n"
                                   "prediction_model: along_plan\n"),
                              "outputs");
  MpcReferenceWriter *ref = mpc_reference_writer_new(mpc);
  size_t per_step = 0, horizon = 0;
  check(mpc_reference_dims(ref, &per_step, &horizon) == MPC_STATUS_OK && per_step == 2,
        "output references: 2 values per step");
  char err[512];
  const double y[2] = {0.1, -0.1};
  Run run = closed_loop(
      mpc, 2000,
      [&](int k) {
        if (k != 0) return;
        check(mpc_reference_write(ref, y, 2, nullptr, 0) == MPC_STATUS_OK, "an output setpoint (ny values)");
        const double x[4] = {0.1, 0.0, -0.1, 0.0};
        check(mpc_reference_write(ref, x, 4, err, sizeof err) == MPC_STATUS_REFUSED,
              std::string("a state-sized reference is refused with outputs: ") + err);
      },
      [](double, double *q) { q[0] = 0.1, q[1] = -0.1; }, kNoTorque);
  std::printf("output reference: final error %.6f rad, %ld heap ops\n", run.final_error, run.heap_ops);
  check(run.all_ok && run.heap_ops == 0, "output references: every update OK, no heap operation");
  check(run.final_error < 2e-3, "the outputs reach their reference");
  mpc_reference_writer_free(ref);
  mpc_destroy(mpc);
}

// ---------------------------------------------------------------- joint trajectories

struct Point {
  std::vector<double> q, qd;
  double t;
};

MpcStatus send(MpcTrajectoryWriter *w, const std::vector<const char *> &names, const std::vector<Point> &points,
               int32_t *code, char *err, size_t err_len, uint64_t *id = nullptr,
               const MpcTrajectoryTolerances *tolerances = nullptr) {
  std::vector<MpcTrajectoryPoint> p;
  for (const Point &pt : points) {
    p.push_back(MpcTrajectoryPoint{pt.q.data(), pt.q.size(), pt.qd.empty() ? nullptr : pt.qd.data(), pt.qd.size(),
                                   nullptr, 0, pt.t});
  }
  if (tolerances == nullptr) {
    return mpc_trajectory_set(w, names.data(), names.size(), p.data(), p.size(), 0.0, id, code, err, err_len);
  }
  return mpc_trajectory_set_with_tolerances(w, names.data(), names.size(), p.data(), p.size(), 0.0, tolerances, id,
                                            code, err, err_len);
}

void check_trajectories() {
  char err[512];
  int32_t code = 99;
  // Before configure: refused, the controller does not know its joints yet.
  MpcHandle *early = mpc_create(yaml(kStateWeights).c_str(), nullptr, err, sizeof err);
  MpcTrajectoryWriter *early_w = mpc_trajectory_writer_new(early);
  check(send(early_w, {"joint1", "joint2"}, {{{0.1, 0.1}, {}, 1.0}}, &code, err, sizeof err) == MPC_STATUS_WRONG_STATE,
        std::string("a trajectory before configure: ") + err);
  mpc_trajectory_writer_free(early_w);
  mpc_destroy(early);

  MpcHandle *mpc = configured(yaml(kStateWeights + "prediction_model: along_plan\n"), "trajectory");
  MpcTrajectoryWriter *w = mpc_trajectory_writer_new(mpc);
  // Joints by name, in another order than the controller's; the last point at rest.
  const std::vector<const char *> names = {"joint2", "joint1"};
  const std::vector<Point> path = {{{-0.1, 0.1}, {-0.2, 0.2}, 0.5}, {{-0.3, 0.3}, {0.0, 0.0}, 1.5}};
  uint64_t id = 0;
  Run run = closed_loop(
      mpc, 2500,
      [&](int k) {
        if (k != 0) return;
        check(send(w, names, path, &code, err, sizeof err, &id) == MPC_STATUS_OK && code == 0 && id > 0,
              std::string("a trajectory by joint name is accepted: ") + err);
      },
      [](double, double *q) { q[0] = 0.3, q[1] = -0.3; }, kNoTorque);
  std::printf("trajectory: final error %.6f rad, %ld heap ops\n", run.final_error, run.heap_ops);
  check(run.all_ok && run.heap_ops == 0, "trajectory: every update OK, no heap operation");
  check(run.final_error < 2e-3, "the arm ends at the last point (joint2 = -0.3, joint1 = 0.3)");
  MpcTrajectoryStatus st{};
  check(mpc_trajectory_status(w, &st) == MPC_STATUS_OK && st.last_id == id &&
            st.last_outcome == MPC_TRAJECTORY_OUTCOME_SUCCEEDED && st.last_error_code == MPC_TRAJECTORY_SUCCESSFUL,
        "the trajectory's outcome: succeeded, code 0");

  // Refusals, each with its FollowJointTrajectory code and a message naming what is wrong.
  check(send(w, {"joint1", "elbow"}, path, &code, err, sizeof err) == MPC_STATUS_REFUSED &&
            code == MPC_TRAJECTORY_INVALID_JOINTS && std::strstr(err, "elbow") != nullptr,
        std::string("an unknown joint: INVALID_JOINTS: ") + err);
  check(send(w, {"joint1"}, {{{0.1}, {}, 1.0}}, &code, err, sizeof err) == MPC_STATUS_REFUSED &&
            code == MPC_TRAJECTORY_INVALID_JOINTS && std::strstr(err, "joint2") != nullptr,
        std::string("a missing joint: INVALID_JOINTS: ") + err);
  check(send(w, names, {{{0.1, 0.1}, {}, 0.5}, {{0.1}, {}, 1.0}}, &code, err, sizeof err) == MPC_STATUS_REFUSED &&
            code == MPC_TRAJECTORY_INVALID_GOAL && std::strstr(err, "points[1].positions") != nullptr,
        std::string("a point of the wrong length: INVALID_GOAL: ") + err);
  check(send(w, names, {{{0.1, 0.1}, {}, -0.5}}, &code, err, sizeof err) == MPC_STATUS_REFUSED &&
            code == MPC_TRAJECTORY_INVALID_GOAL && std::strstr(err, "points[0].time_from_start") != nullptr,
        std::string("a negative time_from_start: INVALID_GOAL: ") + err);
  check(send(w, names, {{{0.1, 0.1}, {}, 1.0}, {{0.2, 0.2}, {}, 0.5}}, &code, err, sizeof err) == MPC_STATUS_REFUSED &&
            code == MPC_TRAJECTORY_INVALID_GOAL && std::strstr(err, "points[1].time_from_start") != nullptr,
        std::string("times not increasing: INVALID_GOAL: ") + err);
  check(send(w, names, {{{NAN, 0.1}, {}, 1.0}}, &code, err, sizeof err) == MPC_STATUS_REFUSED &&
            code == MPC_TRAJECTORY_INVALID_GOAL && std::strstr(err, "joint2") != nullptr,
        std::string("a NaN position: INVALID_GOAL naming the joint: ") + err);
  const char *null_name[2] = {"joint1", nullptr};
  MpcTrajectoryPoint one{path[0].q.data(), 2, nullptr, 0, nullptr, 0, 1.0};
  check(mpc_trajectory_set(w, null_name, 2, &one, 1, 0.0, nullptr, &code, err, sizeof err) ==
            MPC_STATUS_INVALID_ARGUMENT,
        std::string("a null joint name: ") + err);

  // A cancel is reported as such.
  double x[4] = {0.3, 0, -0.3, 0}, u[2] = {0, 0};
  mpc_on_activate(mpc, x, 4, u, 2, err, sizeof err);
  check(send(w, names, {{{0.0, 0.0}, {}, 2.0}}, &code, err, sizeof err, &id) == MPC_STATUS_OK, "a second trajectory");
  for (int k = 0; k < 100; ++k) {
    if (k == 50) check(mpc_trajectory_cancel(w, err, sizeof err) == MPC_STATUS_OK, "cancel");
    mpc_update(mpc, 10.0 + k * kPeriod, kPeriod, x, 4, u, 2);
    Rrbot::step(x, u, kPeriod);
  }
  check(mpc_trajectory_status(w, &st) == MPC_STATUS_OK && st.last_id == id &&
            st.last_outcome == MPC_TRAJECTORY_OUTCOME_CANCELLED && st.holding,
        "the cancelled trajectory's outcome, and the hold");
  mpc_trajectory_writer_free(w);
  mpc_destroy(mpc);
}
// A goal's tolerances: each result code reached in closed loop, the joint at fault named, each
// malformed tolerance refused with INVALID_GOAL naming its field.
void check_trajectory_tolerances() {
  char err[512];
  int32_t code = 99;
  uint64_t id = 0;
  MpcTrajectoryStatus st{};
  MpcHandle *mpc = configured(yaml(kStateWeights + "prediction_model: along_plan\n"), "tolerances");
  MpcTrajectoryWriter *w = mpc_trajectory_writer_new(mpc);
  const std::vector<const char *> names = {"joint1", "joint2"};
  const auto run = [&](const std::vector<Point> &path, const MpcTrajectoryTolerances &tol, int cycles,
                       const char *what) {
    Run r = closed_loop(
        mpc, cycles,
        [&](int k) {
          if (k == 0)
            check(send(w, names, path, &code, err, sizeof err, &id, &tol) == MPC_STATUS_OK && code == 0,
                  std::string(what) + ": accepted: " + err);
        },
        [](double, double *q) { q[0] = 0, q[1] = 0; }, kNoTorque);
    check(r.all_ok && r.heap_ops == 0, std::string(what) + ": every update OK, no heap operation");
    check(mpc_trajectory_status(w, &st) == MPC_STATUS_OK && st.last_id == id, std::string(what) + ": ended");
  };

  // Reachable, with goal tolerances it meets: SUCCESSFUL.
  MpcJointTolerance goal_ok[2] = {{"joint1", 5e-3, -1, 0}, {"joint2", 5e-3, 0, 0}};
  run({{{0.2, -0.2}, {0, 0}, 1.0}}, MpcTrajectoryTolerances{nullptr, 0, goal_ok, 2, 1.0}, 2000, "goal met");
  check(st.last_outcome == MPC_TRAJECTORY_OUTCOME_SUCCEEDED && st.last_error_code == MPC_TRAJECTORY_SUCCESSFUL &&
            st.last_joint == -1,
        "within the goal tolerance: SUCCESSFUL, no joint named");

  // Half a radian of joint2 in 20 ms (the effort limits cannot): joint2 leaves a 1 mrad path.
  MpcJointTolerance path_tight[1] = {{"joint2", 1e-3, 0, 0}};
  run({{{0.0, 0.5}, {}, 0.02}, {{0.0, 0.5}, {0, 0}, 1.0}}, MpcTrajectoryTolerances{path_tight, 1, nullptr, 0, 0},
      300, "path");
  check(st.last_outcome == MPC_TRAJECTORY_OUTCOME_PATH_TOLERANCE_VIOLATED &&
            st.last_error_code == MPC_TRAJECTORY_PATH_TOLERANCE_VIOLATED && st.last_joint == 1 && st.holding,
        "out of the path tolerance: PATH_TOLERANCE_VIOLATED naming joint2 (index 1), holding");

  // A goal 1e-12 rad tight that 50 ms cannot meet: GOAL_TOLERANCE_VIOLATED naming joint1.
  MpcJointTolerance goal_tight[1] = {{"joint1", 1e-12, 0, 0}};
  run({{{0.3, 0.0}, {0, 0}, 0.3}}, MpcTrajectoryTolerances{nullptr, 0, goal_tight, 1, 0.05}, 600, "goal");
  check(st.last_outcome == MPC_TRAJECTORY_OUTCOME_GOAL_TOLERANCE_VIOLATED &&
            st.last_error_code == MPC_TRAJECTORY_GOAL_TOLERANCE_VIOLATED && st.last_joint == 0,
        "out of the goal tolerance after goal_time_tolerance: GOAL_TOLERANCE_VIOLATED naming joint1");

  // Refusals: nothing changes, INVALID_GOAL and the field named.
  const std::vector<Point> one = {{{0.1, 0.1}, {}, 1.0}};
  const auto refused = [&](const MpcTrajectoryTolerances &tol, MpcStatus status, const char *field, const char *what) {
    err[0] = 0;
    code = 99;
    check(send(w, names, one, &code, err, sizeof err, nullptr, &tol) == status && code == MPC_TRAJECTORY_INVALID_GOAL &&
              std::strstr(err, field) != nullptr,
          std::string(what) + ": " + err);
  };
  MpcJointTolerance unknown[1] = {{"elbow", 0.1, 0, 0}};
  refused({nullptr, 0, unknown, 1, 0}, MPC_STATUS_REFUSED, "elbow", "a tolerance of an unknown joint");
  MpcJointTolerance negative[2] = {{"joint1", 0.1, 0, 0}, {"joint2", 0.1, -2.0, 0}};
  refused({negative, 2, nullptr, 0, 0}, MPC_STATUS_REFUSED, "path_tolerance[1].velocity",
          "a velocity tolerance of -2");
  MpcJointTolerance nan_tol[1] = {{"joint1", NAN, 0, 0}};
  refused({nullptr, 0, nan_tol, 1, 0}, MPC_STATUS_REFUSED, "goal_tolerance[0].position", "a NaN tolerance");
  refused({nullptr, 0, nullptr, 0, -1.0}, MPC_STATUS_REFUSED, "goal_time_tolerance",
          "a negative goal_time_tolerance");
  refused({nullptr, 0, nullptr, 0, INFINITY}, MPC_STATUS_REFUSED, "goal_time_tolerance",
          "an infinite goal_time_tolerance");
  MpcJointTolerance no_name[1] = {{nullptr, 0.1, 0, 0}};
  refused({no_name, 1, nullptr, 0, 0}, MPC_STATUS_INVALID_ARGUMENT, "path_tolerance[0].name is null",
          "a null joint name");
  refused({nullptr, 1, nullptr, 0, 0}, MPC_STATUS_INVALID_ARGUMENT, "path_tolerance is null",
          "a null array with a length");
  check(mpc_trajectory_set_with_tolerances(nullptr, names.data(), 2, nullptr, 0, 0.0, nullptr, nullptr, &code, err,
                                           sizeof err) == MPC_STATUS_INVALID_ARGUMENT &&
            std::strstr(err, "writer is null") != nullptr,
        std::string("a null writer: ") + err);
  mpc_trajectory_writer_free(w);
  mpc_destroy(mpc);
}

// The feedback's arrays, in the controller's joint order whatever order the trajectory used:
// the desired state is the trajectory sampled at the cycle's time, the error desired − actual;
// copied without a heap operation; the refusals.
void check_trajectory_feedback() {
  char err[512];
  int32_t code = 99;
  uint64_t id = 0;
  double desired_q[2], desired_v[2], desired_a[2], actual_q[2], actual_v[2], error_q[2], error_v[2];
  MpcTrajectoryFeedbackBuffers buffers{desired_q, desired_v, desired_a, actual_q, actual_v, error_q, error_v, 2};
  MpcTrajectoryStatus st{};

  MpcHandle *early = mpc_create(yaml(kStateWeights).c_str(), nullptr, err, sizeof err);
  MpcTrajectoryWriter *early_w = mpc_trajectory_writer_new(early);
  check(mpc_trajectory_feedback_copy(early_w, &st, &buffers) == MPC_STATUS_WRONG_STATE, "feedback before configure");
  mpc_trajectory_writer_free(early_w);
  mpc_destroy(early);

  MpcHandle *mpc = configured(yaml(kStateWeights + "prediction_model: along_plan\n"), "feedback");
  MpcTrajectoryWriter *w = mpc_trajectory_writer_new(mpc);
  const std::vector<const char *> names = {"joint2", "joint1"};
  long copy_heap_ops = 0;
  bool copied = false;
  closed_loop(
      mpc, 1000,
      [&](int k) {
        if (k == 0) check(send(w, names, {{{-0.1, 0.1}, {-0.2, 0.2}, 0.5}, {{-0.3, 0.3}, {0, 0}, 1.5}}, &code, err,
                               sizeof err, &id) == MPC_STATUS_OK,
                          std::string("a trajectory: ") + err);
        // The feedback of the update at t = 0.5 s, the first point's time.
        if (k != 501) return;
        const auto counted = counting_alloc::count(
            [&] { copied = mpc_trajectory_feedback_copy(w, &st, &buffers) == MPC_STATUS_OK; });
        copy_heap_ops = counted.allocs + counted.frees;
      },
      [](double, double *q) { q[0] = 0, q[1] = 0; }, kNoTorque);
  check(copied && copy_heap_ops == 0, "the feedback is copied without a heap operation");
  std::printf("feedback at t = 0.5 s: desired (%.6f, %.6f), actual (%.6f, %.6f)\n", desired_q[0], desired_q[1],
              actual_q[0], actual_q[1]);
  check(st.active_id == id && std::fabs(st.time_from_start_s - 0.5) < 1e-9, "the status of the same cycle");
  check(std::fabs(desired_q[0] - 0.1) < 1e-12 && std::fabs(desired_q[1] + 0.1) < 1e-12 &&
            std::fabs(desired_v[0] - 0.2) < 1e-12 && std::fabs(desired_v[1] + 0.2) < 1e-12,
        "desired = the first point, in controller order (joint1, joint2)");
  check(std::isfinite(desired_a[0]) && std::isfinite(desired_a[1]), "desired accelerations");
  bool consistent = true, close = true;
  for (int i = 0; i < 2; ++i) {
    consistent = consistent && error_q[i] == desired_q[i] - actual_q[i] && error_v[i] == desired_v[i] - actual_v[i];
    close = close && std::fabs(error_q[i]) < 0.02;
  }
  check(consistent, "error = desired - actual");
  check(close, "the arm is near the desired position (actual = the measured state)");

  double small[1];
  MpcTrajectoryFeedbackBuffers short_buffers{small, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, 1};
  small[0] = 42;
  check(mpc_trajectory_feedback_copy(w, &st, &short_buffers) == MPC_STATUS_BUFFER_TOO_SMALL && small[0] == 42,
        "buffers shorter than the joints: BUFFER_TOO_SMALL, nothing written");
  MpcTrajectoryFeedbackBuffers only_error{nullptr, nullptr, nullptr, nullptr, nullptr, error_q, nullptr, 2};
  check(mpc_trajectory_feedback_copy(w, nullptr, &only_error) == MPC_STATUS_OK, "null arrays are skipped");
  check(mpc_trajectory_feedback_copy(w, nullptr, nullptr) == MPC_STATUS_INVALID_ARGUMENT, "nothing asked for");
  check(mpc_trajectory_feedback_copy(nullptr, &st, nullptr) == MPC_STATUS_INVALID_ARGUMENT, "a null writer");
  mpc_trajectory_writer_free(w);
  mpc_destroy(mpc);
}

// ---------------------------------------------------------------- the plant

// The URDF's rigid-body dynamics (model-urdf's ABA, RK4) against the RRBot's equations written
// out by hand (rrbot_plant.hpp): two independent derivations of the same arm.
void check_plant() {
  char err[512];
  check(mpc_plant_create("<robot name='x'><link", err, sizeof err) == nullptr && std::strstr(err, "URDF") != nullptr,
        std::string("a bad URDF is refused: ") + err);
  MpcPlant *plant = mpc_plant_create(g_urdf.c_str(), err, sizeof err);
  check(plant != nullptr, std::string("plant from the URDF: ") + err);
  if (plant == nullptr) return;
  char name[64];
  check(mpc_plant_dof(plant) == 2, "2 degrees of freedom");
  check(mpc_plant_joint_name(plant, 1, name, sizeof name, nullptr) == MPC_STATUS_OK && std::strcmp(name, "joint2") == 0,
        "joint 1 is joint2");
  check(mpc_plant_joint_name(plant, 2, name, sizeof name, nullptr) == MPC_STATUS_NOT_FOUND, "no joint 2");
  // One step at a time from the same state (the arm swings chaotically: over seconds, any
  // rounding difference grows), along a 2 s swing under varying efforts.
  double x[4] = {0.3, -0.5, -0.2, 0.8}, y[4];
  double worst = 0;
  long heap_ops = 0;
  bool ok = true;
  for (int k = 0; k < 2000; ++k) {
    const double u[2] = {2.0 * std::sin(0.01 * k), -1.5 * std::cos(0.013 * k)};
    std::memcpy(y, x, sizeof x);
    MpcStatus s = MPC_STATUS_OK;
    const auto counted = counting_alloc::count([&] { s = mpc_plant_step(plant, x, 4, u, 2, kPeriod); });
    heap_ops += counted.allocs + counted.frees;
    ok = ok && s == MPC_STATUS_OK;
    Rrbot::step(y, u, kPeriod);
    for (int i = 0; i < 4; ++i) worst = std::fmax(worst, std::fabs(x[i] - y[i]));
  }
  std::printf("plant: 2000 RK4 steps, URDF dynamics vs hand-written RRBot, max one-step difference %.3g, %ld heap ops\n", worst,
              heap_ops);
  check(ok && heap_ops == 0, "every plant step OK, no heap operation");
  // They differ in gravity alone: model-urdf's 9.81 m/s² against rrbot_plant.hpp's 9.80665, about
  // 1e-5 per step here; a missing damping or a wrong inertia would be ~1e-3.
  check(worst < 2e-5, "each URDF plant step equals the hand-written RRBot's (up to the gravity constant)");
  const double u[2] = {0, 0}, nan_u[2] = {NAN, 0};
  check(mpc_plant_step(plant, x, 3, u, 2, kPeriod) == MPC_STATUS_INVALID_ARGUMENT, "a state of the wrong length");
  check(mpc_plant_step(plant, x, 4, u, 2, 0.0) == MPC_STATUS_INVALID_ARGUMENT, "a zero step");
  std::memcpy(y, x, sizeof x);
  check(mpc_plant_step(plant, x, 4, nan_u, 2, kPeriod) == MPC_STATUS_UPDATE_ERROR && std::memcmp(x, y, sizeof x) == 0,
        "a NaN effort is refused and the state left unchanged");
  mpc_plant_destroy(plant);
}
}  // namespace

int main(int argc, char **argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s ROBOT.urdf\n", argv[0]);
    return 2;
  }
  g_urdf = read_file(argv[1]);
  check_prediction_models();
  check_model_removed();
  check_estimator();
  check_preview_of_a_setpoint();
  const Run setpoint = follow_sine(false);
  const Run preview = follow_sine(true);
  check(setpoint.heap_ops == 0 && preview.heap_ops == 0, "references: no heap operation in any update");
  check(preview.rms < 0.5 * setpoint.rms, "an N-step preview tracks the sine better than its current setpoint");
  check_output_references();
  check_trajectories();
  check_trajectory_tolerances();
  check_trajectory_feedback();
  check_plant();
  std::printf("C ABI parity checks: %d ok, %d failed\n", g_checks - g_failures, g_failures);
  return g_failures == 0 ? 0 : 1;
}
