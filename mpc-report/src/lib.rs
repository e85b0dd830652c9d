//! Metrics tables and plots from rosbag2 recordings of the MPC controller.
#![warn(missing_docs)]
