//! rosbag2 (MCAP, CDR) writer and reader for the MPC topics, with the ROS 2 message types they carry.
#![warn(missing_docs)]
