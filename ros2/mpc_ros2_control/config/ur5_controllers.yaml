# The UR5 (example-robot-data's ur_description/urdf/ur5_robot.urdf: six effort-controlled
# joints) under controller_manager with the MPC controller of this package at 1 kHz,
# re-linearising the URDF along the last plan every cycle (`prediction_model: along_plan`).
# The values are mpc-sim's defaults for any arm (mpc-sim/src/arm.rs, docs/simulator.md) worked
# out for the UR5's limits: Q = 1e5 per position, 10 per velocity; R_j = 1 / τ_max,j²,
# S_j = 10 / τ_max,j²; the URDF's effort, position and velocity limits; effort rates
# 100 τ_max per second; terminal weight 10 Q. The same file is an mpc-sim scenario file:
# `mpc-sim sim --urdf ur5_robot.urdf --config ur5_controllers.yaml --prediction-model along_plan`.

controller_manager:
  ros__parameters:
    update_rate: 1000           # Hz

    mpc_controller:
      type: mpc_ros2_control/MpcController

mpc_controller:
  ros__parameters:
    joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
    prediction_horizon: 20
    dt: 0.01
    prediction_model: along_plan
    Q_diag: [100000.0, 10.0, 100000.0, 10.0, 100000.0, 10.0, 100000.0, 10.0, 100000.0, 10.0, 100000.0, 10.0]
    R_diag: [4.4444444444444447e-05, 4.4444444444444447e-05, 4.4444444444444447e-05, 0.0012755102040816326, 0.0012755102040816326, 0.0012755102040816326]
    S_diag: [0.00044444444444444447, 0.00044444444444444447, 0.00044444444444444447, 0.012755102040816327, 0.012755102040816327, 0.012755102040816327]
    state_lower: [-6.28318530718, -3.15, -6.28318530718, -3.15, -3.14159265359, -3.15, -6.28318530718, -3.2, -6.28318530718, -3.2, -6.28318530718, -3.2]
    state_upper: [6.28318530718, 3.15, 6.28318530718, 3.15, 3.14159265359, 3.15, 6.28318530718, 3.2, 6.28318530718, 3.2, 6.28318530718, 3.2]
    velocity_indices: [1, 3, 5, 7, 9, 11]
    input_lower: [-150.0, -150.0, -150.0, -28.0, -28.0, -28.0]
    input_upper: [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
    input_rate_lower: [-15000.0, -15000.0, -15000.0, -2800.0, -2800.0, -2800.0]
    input_rate_upper: [15000.0, 15000.0, 15000.0, 2800.0, 2800.0, 2800.0]
    terminal_cost: scaled_q
    terminal_cost_scale: 10.0
    reference_preview: true
