# docs/benchmarks.md, task space beside joint space: the xArm7's joint-space loop at 1 kHz
# from the task scenarios' start pose, along_plan, riccati, the arm's default horizon; the
# arm's default sine (0.3 rad, 0.25 Hz) about the start pose. Run beside the built-in task
# scenarios: `mpc-sim bench --urdf xarm7.urdf --configs docs/bench/xarm7-joint.yaml
# --scenarios cartesian,obstacle,table`.
controller_manager:
  ros__parameters:
    update_rate: 1000
mpc_controller:
  ros__parameters:
    solver: riccati
sim:
  physics_rate: 4000
  initial_state: [0.0, 0.0, -0.3, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.3, 0.0, 0.0, 0.0]
  prediction_model: { kind: along_plan, linearize_at: [0.0, -0.3, 0.0, 1.0, 0.0, 1.3, 0.0] }
  reference: { offset: [0.0, -0.3, 0.0, 1.0, 0.0, 1.3, 0.0] }
