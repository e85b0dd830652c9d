mpc_controller:
  ros__parameters:
    joints: [joint1, joint2]
    prediction_horizon: 10
    dt: 0.01
    A_data: [1.0, 0.01, 0.0, 0.0,
             0.0, 1.0,  0.0, 0.0,
             0.0, 0.0,  1.0, 0.01,
             0.0, 0.0,  0.0, 1.0]
    B_data: [0.00005, 0.0,
             0.01,    0.0,
             0.0,     0.00005,
             0.0,     0.01]
    Q_diag: [100.0, 1.0, 100.0, 1.0]
    R_diag: [0.1, 0.1]
    S_diag: [1.0, 1.0]
    state_lower: [-3.1, -5.0, -3.1, -5.0]
    state_upper: [3.1, 5.0, 3.1, 5.0]
    velocity_indices: [1, 3]
    input_lower: [-3.0, -3.0]
    input_upper: [3.0, 3.0]
    input_rate_lower: [-10.0, -10.0]
    input_rate_upper: [10.0, 10.0]
