# Scenario `tracking`: the framework's recommended setup on the same robot, with the same
# limits and the same reference as `seed`.
#
# What changes against `seed`, and why:
# - terminal_cost: dare. The terminal weight is the infinite-horizon LQR cost-to-go, so the
#   20-step horizon behaves like an infinite one near the reference: this is what keeps the
#   upright (unstable) arm up. Without it (`seed`) the arm falls.
# - reference_preview: true, and the simulation sends the sine sampled at the N future steps
#   t + k dt (N x nx values), so the controller sees where the reference is going.
# - the prediction model keeps its affine term c_d (gravity not balanced at the operating
#   point). Upright at rest the operating point is an equilibrium, so c_d = 0 here; it matters
#   as soon as the model is linearised elsewhere (sim.prediction_model.linearize_at).
# - weights Q = [100, 300, 100, 300], R = [0.05, 0.05], S = [1, 1]. The reference carries the
#   sine's velocity, so a velocity error is a tracking (phase) error too: weighting it is what
#   removes the lag that preview alone leaves. R is halved: it penalises the absolute effort,
#   and this sine (on both joints) needs about 2.5 N m on joint 1. Higher position gains (Q_q >= 300 with
#   Q_qd <= 10, or R <= 0.03 with S = 1) make the first, rate-limited effort ramp overshoot
#   from rest, and with +-10 N m/s the arm cannot be caught again: it falls. The chosen point
#   sits in the middle of a plateau of equally good settings (see results-sim.md).
# Limits (positions +-3.10 rad hard, velocities +-5 rad/s soft, efforts +-3 N m, effort rate
# +-10 N m/s), horizon, step and reference are `seed`'s. From rest upright the arm is caught
# from joint-1 tilts up to about 0.08 rad; at 0.1 rad it falls (the limits, not the tuning).

controller_manager:
  ros__parameters:
    update_rate: 100            # Hz: how often the controller's update() runs

mpc_controller:
  ros__parameters:
    joints: [joint1, joint2]
    prediction_horizon: 20
    dt: 0.01                    # s
    Q_diag: [100.0, 300.0, 100.0, 300.0]
    R_diag: [0.05, 0.05]
    S_diag: [1.0, 1.0]
    state_lower: [-3.10, -5.0, -3.10, -5.0]
    state_upper: [3.10, 5.0, 3.10, 5.0]
    velocity_indices: [1, 3]
    slack_rho_1: 100.0
    slack_rho_2: 10.0
    input_lower: [-3.0, -3.0]
    input_upper: [3.0, 3.0]
    input_rate_lower: [-10.0, -10.0]
    input_rate_upper: [10.0, 10.0]
    max_iterations: 4000
    abs_tol: 1.0e-5
    rel_tol: 1.0e-5
    terminal_cost: dare
    reference_preview: true

sim:
  duration: 65.0
  physics_rate: 1000
  initial_state: [0.0, 0.0, 0.0, 0.0]
  reference:
    amplitude: [0.05, 0.05]
    frequency: 0.5
    offset: [0.0, 0.0]
    velocity: derivative
    preview: true               # send the sine at t + k dt, k = 1..N (N x nx values)
  prediction_model:
    linearize_at: [0.0, 0.0]
    affine: true
