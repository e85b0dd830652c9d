# Scenario `hard-baseline`: `seed` with hard velocity bounds, the original's baseline.
#
# Everything else is `seed`'s: N = 20, dt = 0.01 s, Q = [100, 1, 100, 1], R = [0.1, 0.1],
# S = [1, 1], |q| <= 3.10 rad, |qd| <= 5 rad/s, |tau| <= 3 N m, |dtau/dt| <= 10 N m/s, model
# linearised upright without an affine term, no terminal cost, the sine setpoint 0.05 rad at
# 0.5 Hz, 65 s. With hard velocity bounds a state that has left them (a falling arm) makes the
# QP infeasible: those cycles are held, flagged and counted.

controller_manager:
  ros__parameters:
    update_rate: 100            # Hz: how often the controller's update() runs

mpc_controller:
  ros__parameters:
    joints: [joint1, joint2]
    prediction_horizon: 20
    dt: 0.01                    # s
    Q_diag: [100.0, 1.0, 100.0, 1.0]
    R_diag: [0.1, 0.1]
    S_diag: [1.0, 1.0]
    state_lower: [-3.10, -5.0, -3.10, -5.0]   # rad, rad/s (interleaved q1, qd1, q2, qd2)
    state_upper: [3.10, 5.0, 3.10, 5.0]
    velocity_indices: []        # every state bound is hard (no slacks)
    input_lower: [-3.0, -3.0]   # N m
    input_upper: [3.0, 3.0]
    input_rate_lower: [-10.0, -10.0]   # N m / s
    input_rate_upper: [10.0, 10.0]
    max_iterations: 4000
    abs_tol: 1.0e-5
    rel_tol: 1.0e-5
    terminal_cost: none
    reference_preview: false
    # solver: osqp             # the original's backend; the default here is riccati

sim:
  duration: 65.0                # s of simulated time
  physics_rate: 1000            # Hz: RK4 step of the nonlinear plant
  initial_state: [0.0, 0.0, 0.0, 0.0]   # [q1, qd1, q2, qd2], rad and rad/s
  reference:
    amplitude: [0.05, 0.05]     # rad per joint: q_ref = offset + amplitude sin(2 pi f t)
    frequency: 0.5              # Hz
    offset: [0.0, 0.0]          # rad
    velocity: derivative        # qd_ref = amplitude 2 pi f cos(2 pi f t); `zero` for qd_ref = 0
    preview: false              # send one setpoint (nx values, the sine now) per cycle
  prediction_model:
    linearize_at: [0.0, 0.0]    # q0 (rad), at rest, with the static-hold effort g(q0)
    affine: false               # A_d, B_d only, as the original's hand-typed model
