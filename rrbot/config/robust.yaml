# Scenario `robust`: `tracking` on a plant that is not the model, with the offset-free MPC.
#
# The plant (sim.plant, sim.sensors) differs from the URDF the prediction model comes from:
# - every link 20 % heavier (mass and inertia x 1.2): gravity and inertia torques the model
#   underestimates;
# - Coulomb friction of 0.05 N m on each joint (smoothed over 1 mrad/s), not in the URDF;
# - a 0.3 N m torque on joint 1 from t = 5 s (a push the model knows nothing about);
# - velocity measured with white noise of sigma = 0.01 rad/s (seeded: runs repeat exactly).
#
# The controller is `tracking`'s with the estimator on (estimator: kalman, disturbance:
# input): a steady-state Kalman filter estimates a constant effort on each joint with the
# state and filters the velocities; the QP plans the total effort u + d with the nominal
# model and the limits bound u (docs/formulation.md, "Offset-free MPC"). Compare with
# `rrbot bench --scenarios robust --estimators none,kalman`: without the estimator this
# plant falls.
#
# Tuning (measured on this scenario, docs/benchmarks.md): velocity weights 100 instead of
# `tracking`'s 300, and an effort-rate limit of +-20 N m/s instead of `tracking`'s +-10 (the
# URDF's drive limit of +-3 N m is kept: it is the robot's). Why the rate limit: the heavier
# arm needs 1.2x the effort the model plans, and from rest the first, rate-limited effort
# ramp at +-10 N m/s cannot catch it once the disturbance estimate moves at the speed that
# removes the offset (the arm falls within 3 s); at +-20 it is caught, at +-15 too. Perfect
# tracking of this sine on this plant needs 3.08 N m on joint 1 at its peaks (the push adds
# 0.3): the drive saturates there, whatever the controller.
#
# Noise covariances per 10 ms step: positions exact (1e-10), velocities with the sensor's
# variance (1e-4 = 0.01^2); model error 1e-8 per step on the velocities; the disturbance a
# fast random walk (1e-3 per step). The +20 % links are an input-multiplicative error: the
# disturbance the filter has to follow is about -u/6, a 0.5 Hz signal, not a constant, so a
# slow estimate (1e-6, the first tuning) lags it and leaves 7 mrad; 3e-4 to 3e-3 give
# 3.8 to 3.4 mrad, every noise seed alike.

controller_manager:
  ros__parameters:
    update_rate: 100

mpc_controller:
  ros__parameters:
    joints: [joint1, joint2]
    prediction_horizon: 20
    dt: 0.01
    Q_diag: [100.0, 100.0, 100.0, 100.0]
    R_diag: [0.05, 0.05]
    S_diag: [1.0, 1.0]
    state_lower: [-3.10, -5.0, -3.10, -5.0]
    state_upper: [3.10, 5.0, 3.10, 5.0]
    velocity_indices: [1, 3]
    slack_rho_1: 100.0
    slack_rho_2: 10.0
    input_lower: [-3.0, -3.0]
    input_upper: [3.0, 3.0]
    input_rate_lower: [-20.0, -20.0]
    input_rate_upper: [20.0, 20.0]
    max_iterations: 4000
    abs_tol: 1.0e-5
    rel_tol: 1.0e-5
    terminal_cost: dare
    reference_preview: true
    estimator: kalman
    disturbance: input
    estimator_process_noise: [1.0e-10, 1.0e-8, 1.0e-10, 1.0e-8]
    estimator_disturbance_noise: [1.0e-3, 1.0e-3]
    estimator_measurement_noise: [1.0e-10, 1.0e-4, 1.0e-10, 1.0e-4]

sim:
  duration: 30.0
  physics_rate: 1000
  initial_state: [0.0, 0.0, 0.0, 0.0]
  reference:
    amplitude: [0.05, 0.05]
    frequency: 0.5
    offset: [0.0, 0.0]
    velocity: derivative
    preview: true
  prediction_model:
    linearize_at: [0.0, 0.0]
    affine: true
  plant:
    link_mass_scale: 1.2
    coulomb_friction: [0.05, 0.05]
    friction_velocity_scale: 0.001
    disturbance: { effort: [0.3, 0.0], start: 5.0 }
  sensors:
    velocity_noise: 0.01
    seed: 1
