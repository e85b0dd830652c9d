# The RRBot (rrbot/description/rrbot.urdf: two effort-controlled joints, q = 0 upright) under
# controller_manager with the MPC controller of this package. Values are rrbot/config/
# tracking.yaml's (see the comments there for why), at a 1 kHz control loop.
#
# Types matter to ROS: a double parameter must be written as a double (`100.0`, not `100`),
# or declaring it fails. Parameters the library marks "reconfigure" are read-only for ROS:
# they are read from this file when the controller is loaded.

controller_manager:
  ros__parameters:
    update_rate: 1000           # Hz; the controller's expected period T = 1 / update_rate

    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

    mpc_controller:
      type: mpc_ros2_control/MpcController

mpc_controller:
  ros__parameters:
    joints: [joint1, joint2]
    prediction_horizon: 20
    dt: 0.01                    # s, the prediction step (the loop runs at 1 ms)
    Q_diag: [100.0, 300.0, 100.0, 300.0]    # live
    R_diag: [0.05, 0.05]                    # live
    S_diag: [1.0, 1.0]                      # live
    state_lower: [-3.10, -5.0, -3.10, -5.0]
    state_upper: [3.10, 5.0, 3.10, 5.0]
    velocity_indices: [1, 3]
    slack_rho_1: 100.0
    slack_rho_2: 10.0
    input_lower: [-3.0, -3.0]
    input_upper: [3.0, 3.0]
    input_rate_lower: [-10.0, -10.0]        # N m / s
    input_rate_upper: [10.0, 10.0]
    max_iterations: 4000
    abs_tol: 1.0e-5
    rel_tol: 1.0e-5
    terminal_cost: dare
    reference_preview: true
    solver: activeset
    max_consecutive_failures: 50            # then update() returns ERROR (fallback_controllers)
    # Every key above is the library's: the same file configures the Rust controller directly
    # (mpc_create(text, "mpc_controller") in the C ABI, MpcController::load_parameters_yaml),
    # which refuses keys it does not know. The plugin's own parameters are left at their defaults here:
    # the prediction model is the URDF controller_manager received as robot_description
    # (linearised at rest at q = 0), and ~/diagnostics is published every cycle. To change
    # them, set them for the plugin only, e.g. in the launch file or a second parameter file:
    #   robot_description / urdf_path: "..."   linearize_at: [0.0, 0.0]
    #   diagnostics_decimation: 10             # every 10th cycle (100 Hz)
