// The RRBot plant (rrbot/description/rrbot.urdf) in C++: what this package's simulated-RRBot
// hardware component (mpc_ros2_control/RrbotSystem) integrates, and what the C++ code closing
// the loop through the C ABI simulates (this package's tests, mpc-capi/tests/cpp).
// Header-only, no dependencies.
#ifndef MPC_ROS2_CONTROL__RRBOT_PLANT_HPP_
#define MPC_ROS2_CONTROL__RRBOT_PLANT_HPP_

#include <cmath>

// The RRBot (rrbot/description/rrbot.urdf): two 1 kg links, centre of mass 0.45 m from the
// joint, joint 2 0.9 m above joint 1, inertia about the centre of mass 0.084167 kg m² about
// the joint axis, viscous damping 0.7 N m s/rad, q = 0 upright. A planar double pendulum,
// integrated with RK4 at the control period.
struct Rrbot {
  static constexpr double m = 1.0, c = 0.45, l1 = 0.9, inertia = 0.084167, damping = 0.7, g = 9.80665;

  // The mass matrix at joint 2's angle q2: {m11, m12, m22}.
  static void mass_matrix(double q2, double mass[3]) {
    const double c2 = std::cos(q2);
    mass[0] = 2 * inertia + m * c * c + m * (l1 * l1 + c * c + 2 * l1 * c * c2);
    mass[1] = inertia + m * (c * c + l1 * c * c2);
    mass[2] = inertia + m * c * c;
  }

  // The efforts that hold the arm still at (q1, q2) against gravity, g(q).
  static void gravity(double q1, double q2, double tau[2]) {
    tau[0] = -g * ((m * c + m * l1) * std::sin(q1) + m * c * std::sin(q1 + q2));
    tau[1] = -g * m * c * std::sin(q1 + q2);
  }

  // x = [q1, q1dot, q2, q2dot] -> dx/dt
  static void derivative(const double x[4], const double u[2], double dx[4]) {
    const double q1 = x[0], v1 = x[1], q2 = x[2], v2 = x[3];
    double mass[3], gravity_tau[2];
    mass_matrix(q2, mass);
    gravity(q1, q2, gravity_tau);
    const double m11 = mass[0], m12 = mass[1], m22 = mass[2];
    const double h = m * l1 * c * std::sin(q2);
    const double r1 = u[0] + h * (2 * v1 * v2 + v2 * v2) - gravity_tau[0] - damping * v1;
    const double r2 = u[1] - h * v1 * v1 - gravity_tau[1] - damping * v2;
    const double det = m11 * m22 - m12 * m12;
    dx[0] = v1;
    dx[1] = (m22 * r1 - m12 * r2) / det;
    dx[2] = v2;
    dx[3] = (m11 * r2 - m12 * r1) / det;
  }

  static void step(double x[4], const double u[2], double h) {
    double k1[4], k2[4], k3[4], k4[4], t[4];
    derivative(x, u, k1);
    for (int i = 0; i < 4; ++i) t[i] = x[i] + 0.5 * h * k1[i];
    derivative(t, u, k2);
    for (int i = 0; i < 4; ++i) t[i] = x[i] + 0.5 * h * k2[i];
    derivative(t, u, k3);
    for (int i = 0; i < 4; ++i) t[i] = x[i] + h * k3[i];
    derivative(t, u, k4);
    for (int i = 0; i < 4; ++i) x[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
};

#endif  // MPC_ROS2_CONTROL__RRBOT_PLANT_HPP_
