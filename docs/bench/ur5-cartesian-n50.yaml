# docs/benchmarks.md, task space at N = 50: the UR5 at 1 kHz from the task scenarios' start
# pose, along_plan, riccati, horizon 50 (0.5 s at dt = 0.01 s).
controller_manager:
  ros__parameters:
    update_rate: 1000
mpc_controller:
  ros__parameters:
    prediction_horizon: 50
    solver: riccati
sim:
  physics_rate: 4000
  initial_state: [0.0, 0.0, -1.2, 0.0, 1.5, 0.0, -1.87, 0.0, -1.57, 0.0, 0.0, 0.0]
  prediction_model: { kind: along_plan, linearize_at: [0.0, -1.2, 1.5, -1.87, -1.57, 0.0] }
  task:
    kind: cartesian
