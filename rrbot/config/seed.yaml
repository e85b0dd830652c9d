# Scenario `seed`: the original controller's configuration, value for value.
#
# The original ran this on the RRBot in Gazebo with OSQP. Here the solver is the framework's
# default (riccati, the structured solver) unless `rrbot sim --solver osqp` is given: the
# problem is the same, only the solver differs. The prediction model is what the original typed in by
# hand, now derived from the URDF: linearised upright at rest (q = 0) and discretised with a
# zero-order hold at dt, without an affine term. No terminal cost, one setpoint per cycle (the
# current value of the sine), as the original's reference publisher sent it.
#
# Upright (q = 0) the RRBot is an inverted double pendulum, and N = 20 steps of 10 ms without a
# terminal cost does not stabilise it: expect the arm to fall. The run still goes on for its
# whole duration, every failed cycle held, flagged and counted.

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
    velocity_indices: [1, 3]    # velocity bounds are soft
    slack_rho_1: 100.0
    slack_rho_2: 10.0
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
