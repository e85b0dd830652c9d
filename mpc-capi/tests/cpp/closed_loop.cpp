// The RRBot closed loop driven through the C ABI exactly as controller_manager drives a
// controller: create (parameters), configure, activate, update at 1 kHz from a simulated
// plant, a reference change, a live Q retune, a refused retune, deactivate, cleanup — then
// the failure paths: bad YAML, wrong array lengths, bad references, a panic caught and the
// handle poisoned until cleanup.
//
// Every heap operation of the process (the Rust library's included) is counted while a call to
// mpc_update is in flight (counting_alloc.hpp).
//
// Usage: closed_loop PARAMS.yaml ROBOT.urdf TRACE.txt
// The trace records, per cycle, the state handed to mpc_update and the command it wrote (as
// hexadecimal floats, exact), and the events in between, so that the Rust test can replay
// the same inputs into the Rust controller and compare the commands bit for bit.

#include "checks.hpp"
#include "counting_alloc.hpp"
#include "mpc_capi.h"
#include "mpc_ros2_control/rrbot_plant.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

// ---------------------------------------------------------------- checks

namespace {
using checks::check;
using checks::g_checks;
using checks::g_failures;
using checks::read_file;

void hex_values(std::FILE *out, const double *v, size_t n) {
  for (size_t i = 0; i < n; ++i) std::fprintf(out, " %a", v[i]);
  std::fprintf(out, "\n");
}

// ---------------------------------------------------------------- the scenario

constexpr double kPeriod = 0.001;  // 1 kHz, as controller_manager's update_rate
constexpr int kCycles = 3000;

struct Counts {
  long allocs = 0, frees = 0, updates = 0;
};

// One update with the allocator counting; the command goes to the trace.
MpcStatus counted_update(MpcHandle *mpc, double t, const double x[4], double u[2], Counts &counts) {
  const long a0 = counting_alloc::allocs.load(), f0 = counting_alloc::frees.load();
  counting_alloc::counting.store(true);
  const MpcStatus s = mpc_update(mpc, t, kPeriod, x, 4, u, 2);
  counting_alloc::counting.store(false);
  counts.allocs += counting_alloc::allocs.load() - a0;
  counts.frees += counting_alloc::frees.load() - f0;
  ++counts.updates;
  return s;
}

// The counter sees both sides: a C allocation, and the Rust library's (the interface name
// query builds a Vec<String>). Without this the zero below could be a blind counter's zero.
void check_counter_sees_allocations(MpcHandle *mpc) {
  char name[64];
  const long a0 = counting_alloc::allocs.load();
  counting_alloc::counting.store(true);
  void *volatile p = std::malloc(16);
  counting_alloc::counting.store(false);
  std::free(p);
  check(counting_alloc::allocs.load() - a0 == 1, "the counter sees a C malloc");
  const long a1 = counting_alloc::allocs.load(), f1 = counting_alloc::frees.load();
  counting_alloc::counting.store(true);
  mpc_interface_name(mpc, MPC_INTERFACE_KIND_STATE, 0, name, sizeof name, nullptr);
  counting_alloc::counting.store(false);
  check(counting_alloc::allocs.load() > a1 && counting_alloc::frees.load() > f1, "the counter sees the Rust library's allocations");
}

void check_interfaces(MpcHandle *mpc) {
  char name[64];
  check(mpc_interface_count(mpc, MPC_INTERFACE_KIND_STATE) == 4, "4 state interfaces");
  check(mpc_interface_count(mpc, MPC_INTERFACE_KIND_COMMAND) == 2, "2 command interfaces");
  check(mpc_interface_name(mpc, MPC_INTERFACE_KIND_STATE, 1, name, sizeof name, nullptr) == MPC_STATUS_OK &&
            std::strcmp(name, "joint1/velocity") == 0,
        "state interface 1 is joint1/velocity");
  check(mpc_interface_name(mpc, MPC_INTERFACE_KIND_COMMAND, 1, name, sizeof name, nullptr) == MPC_STATUS_OK &&
            std::strcmp(name, "joint2/effort") == 0,
        "command interface 1 is joint2/effort");
  size_t needed = 0;
  check(mpc_interface_name(mpc, MPC_INTERFACE_KIND_STATE, 0, name, 3, &needed) == MPC_STATUS_BUFFER_TOO_SMALL &&
            needed == std::strlen("joint1/position") + 1,
        "a too small name buffer is refused with the size it needs");
  check(mpc_interface_name(mpc, MPC_INTERFACE_KIND_STATE, 9, name, sizeof name, nullptr) == MPC_STATUS_NOT_FOUND,
        "interface index out of range");
}

void check_parameters(MpcParameters *params) {
  char name[64], description[512];
  MpcParamDescription d{};
  bool found_q = false;
  for (size_t i = 0; i < mpc_param_count(); ++i) {
    check(mpc_param_describe(params, i, &d, name, sizeof name, description, sizeof description) == MPC_STATUS_OK,
          "describe every parameter");
    if (std::strcmp(name, "Q_diag") == 0) {
      found_q = true;
      check(d.ty == MPC_PARAM_TYPE_DOUBLE_ARRAY && d.live && !d.read_only_now && d.has_value,
            "Q_diag: a live double array, settable while active");
    }
    if (std::strcmp(name, "prediction_horizon") == 0) {
      check(d.ty == MPC_PARAM_TYPE_INTEGER && !d.live && d.read_only_now, "prediction_horizon: read-only while active");
    }
  }
  check(found_q, "Q_diag is in the parameter table");
  int64_t horizon = 0;
  check(mpc_param_get_integer(params, "prediction_horizon", &horizon) == MPC_STATUS_OK && horizon == 20,
        "get prediction_horizon = 20");
  double q[8];
  size_t len = 0;
  check(mpc_param_get_double_array(params, "Q_diag", q, 8, &len) == MPC_STATUS_OK && len == 4 && q[0] == 200.0,
        "get Q_diag (as retuned)");
  size_t count = 0;
  check(mpc_param_get_string(params, "joints", 1, name, sizeof name, nullptr, &count) == MPC_STATUS_OK &&
            count == 2 && std::strcmp(name, "joint2") == 0,
        "get joints[1]");
  double dt = 0;
  check(mpc_param_get_double(params, "Q_diag", &dt) == MPC_STATUS_INVALID_ARGUMENT, "a getter of the wrong type");
  check(mpc_param_get_double(params, "no_such_parameter", &dt) == MPC_STATUS_NOT_FOUND, "an unknown parameter");
}

// The closed loop: returns the trace's events and records them.
bool run_closed_loop(MpcHandle *mpc, MpcParameters *params, MpcReferenceWriter *reference, std::FILE *trace) {
  char err[512];
  double x[4] = {0.02, 0.0, -0.01, 0.0};
  double u[2] = {0.0, 0.0};
  check(mpc_on_activate(mpc, x, 4, u, 2, err, sizeof err) == MPC_STATUS_OK, std::string("activate: ") + err);
  Counts counts;
  for (int k = 0; k < kCycles; ++k) {
    if (k == 500) {  // a reference change: a setpoint, nx values
      const double r[4] = {0.05, 0.0, -0.05, 0.0};
      check(mpc_reference_write(reference, r, 4, nullptr, 0) == MPC_STATUS_OK, "reference setpoint accepted");
      std::fprintf(trace, "R %d", k);
      hex_values(trace, r, 4);
      const double bad[3] = {0.0, 0.0, 0.0};
      check(mpc_reference_write(reference, bad, 3, err, sizeof err) == MPC_STATUS_REFUSED &&
                std::strstr(err, "4") != nullptr,
            std::string("a reference of the wrong length is refused: ") + err);
      const double nan[4] = {0.0, NAN, 0.0, 0.0};
      check(mpc_reference_write(reference, nan, 4, err, sizeof err) == MPC_STATUS_REFUSED,
            std::string("a NaN reference is refused: ") + err);
    }
    if (k == 1500) {  // a live Q retune, and a refused one
      const double q[4] = {200.0, 300.0, 200.0, 300.0};
      check(mpc_param_set_double_array(params, "Q_diag", q, 4, err, sizeof err) == MPC_STATUS_OK,
            std::string("live Q retune: ") + err);
      std::fprintf(trace, "P %d Q_diag", k);
      hex_values(trace, q, 4);
      check(mpc_param_set_integer(params, "prediction_horizon", 30, err, sizeof err) == MPC_STATUS_REFUSED &&
                std::strstr(err, "prediction_horizon") != nullptr,
            std::string("a structural parameter is refused while active: ") + err);
      const double negative[4] = {-1.0, 1.0, 1.0, 1.0};
      check(mpc_param_set_double_array(params, "Q_diag", negative, 4, err, sizeof err) != MPC_STATUS_OK,
            std::string("a negative weight is refused: ") + err);
    }
    std::fprintf(trace, "S %d", k);
    hex_values(trace, x, 4);
    const MpcStatus s = counted_update(mpc, k * kPeriod, x, u, counts);
    check(s == MPC_STATUS_OK, "update " + std::to_string(k));
    std::fprintf(trace, "U %d", k);
    hex_values(trace, u, 2);
    Rrbot::step(x, u, kPeriod);
  }
  std::printf("closed loop: %ld updates, %ld allocations, %ld frees; final q = (%.4f, %.4f)\n", counts.updates,
              counts.allocs, counts.frees, x[0], x[2]);
  check(counts.allocs == 0 && counts.frees == 0, "no heap operation in any update (C side counted)");
  check(std::fabs(x[0] - 0.05) < 0.01 && std::fabs(x[2] + 0.05) < 0.01, "the arm reached the new setpoint");
  const size_t n = mpc_diagnostics_len(mpc);
  std::vector<double> diag(n);
  check(n == 34 && mpc_diagnostics_copy(mpc, diag.data(), n) == MPC_STATUS_OK && diag[0] == 4 && diag[1] == 2,
        "diagnostics: 34 values, nx = 4, nu = 2");
  char field[64];
  check(mpc_diagnostics_field_name(mpc, 4, field, sizeof field, nullptr) == MPC_STATUS_OK, "diagnostics field names");
  return true;
}

void check_bad_input(const std::string &yaml) {
  char err[512] = {0};
  MpcHandle *bad = mpc_create("joints: [", nullptr, err, sizeof err);
  check(bad == nullptr && std::strlen(err) > 0, std::string("bad YAML is refused: ") + err);
  MpcHandle *mpc = mpc_create(yaml.c_str(), "mpc_controller", err, sizeof err);
  check(mpc != nullptr, "create");
  check(mpc_param_set_integer(nullptr, "x", 1, err, sizeof err) == MPC_STATUS_INVALID_ARGUMENT, "null client");
  double x[4] = {0, 0, 0, 0}, u[2];
  check(mpc_update(mpc, 0.0, kPeriod, x, 4, u, 2) == MPC_STATUS_WRONG_STATE, "update before configure");
  check(mpc_on_activate(mpc, x, 4, nullptr, 0, err, sizeof err) == MPC_STATUS_WRONG_STATE, "activate before configure");
  mpc_destroy(mpc);
}

void check_panic(MpcHandle *mpc) {
  char err[512];
  double x[4] = {0, 0, 0, 0}, u[2] = {0, 0};
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, std::string("reconfigure: ") + err);
  check(mpc_on_activate(mpc, x, 4, nullptr, 0, err, sizeof err) == MPC_STATUS_OK, "reactivate");
  check(mpc_update(mpc, 0.0, kPeriod, x, 3, u, 2) == MPC_STATUS_INVALID_ARGUMENT, "a state array of the wrong length");
  check(mpc_last_update_error(mpc, err, sizeof err) == MPC_STATUS_OK && std::strstr(err, "expected 4") != nullptr,
        std::string("the wrong length is explained: ") + err);
  check(mpc_update(mpc, 0.0, kPeriod, x, 4, u, 1) == MPC_STATUS_INVALID_ARGUMENT, "a command array of the wrong length");
  check(mpc_update(mpc, 0.0, kPeriod, nullptr, 4, u, 2) == MPC_STATUS_INVALID_ARGUMENT, "a null state array");
  mpc_debug_inject_panic(mpc);
  check(mpc_update(mpc, 0.0, kPeriod, x, 4, u, 2) == MPC_STATUS_PANIC, "a panic is caught and reported");
  check(mpc_is_poisoned(mpc), "the handle is poisoned");
  check(mpc_update(mpc, 0.0, kPeriod, x, 4, u, 2) == MPC_STATUS_POISONED, "a poisoned handle refuses updates");
  check(mpc_on_deactivate(mpc, err, sizeof err) == MPC_STATUS_OK, "deactivate a poisoned handle");
  check(mpc_on_cleanup(mpc, err, sizeof err) == MPC_STATUS_OK && !mpc_is_poisoned(mpc), "cleanup clears the poison");
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, "configure after the panic");
  check(mpc_on_shutdown(mpc, err, sizeof err) == MPC_STATUS_OK && mpc_state(mpc) == MPC_LIFECYCLE_STATE_FINALIZED,
        "shutdown");
}
}  // namespace

int main(int argc, char **argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s PARAMS.yaml ROBOT.urdf TRACE.txt\n", argv[0]);
    return 2;
  }
  const std::string yaml = read_file(argv[1]);
  const std::string urdf = read_file(argv[2]);
  std::FILE *trace = std::fopen(argv[3], "w");
  if (trace == nullptr) return 2;
  char err[512];

  MpcHandle *mpc = mpc_create(yaml.c_str(), "mpc_controller", err, sizeof err);
  check(mpc != nullptr, std::string("create: ") + err);
  if (mpc == nullptr) return 1;
  check(mpc_set_model_urdf(mpc, urdf.c_str(), nullptr, 0, err, sizeof err) == MPC_STATUS_OK,
        std::string("model from the URDF: ") + err);
  check(mpc_set_expected_period(mpc, kPeriod, err, sizeof err) == MPC_STATUS_OK, "expected period 1 ms");
  check(mpc_on_configure(mpc, err, sizeof err) == MPC_STATUS_OK, std::string("configure: ") + err);
  check(mpc_state(mpc) == MPC_LIFECYCLE_STATE_INACTIVE, "inactive after configure");
  check_interfaces(mpc);
  check_counter_sees_allocations(mpc);
  MpcParameters *params = mpc_parameters_new(mpc);
  MpcReferenceWriter *reference = mpc_reference_writer_new(mpc);

  run_closed_loop(mpc, params, reference, trace);
  check_parameters(params);
  check(mpc_on_deactivate(mpc, err, sizeof err) == MPC_STATUS_OK, "deactivate");
  check(mpc_on_cleanup(mpc, err, sizeof err) == MPC_STATUS_OK && mpc_state(mpc) == MPC_LIFECYCLE_STATE_UNCONFIGURED,
        "cleanup");
  check_panic(mpc);

  mpc_reference_writer_free(reference);
  mpc_parameters_free(params);
  mpc_destroy(mpc);
  check_bad_input(yaml);
  std::fclose(trace);
  std::printf("C ABI checks: %d ok, %d failed\n", g_checks - g_failures, g_failures);
  return g_failures == 0 ? 0 : 1;
}
