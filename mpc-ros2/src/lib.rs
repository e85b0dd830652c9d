//! The MPC controller as a ROS 2 node over DDS (ros2-client / RustDDS).
#![warn(missing_docs)]
