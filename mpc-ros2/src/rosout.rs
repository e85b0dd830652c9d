//! The node's log lines, to the process log (the `log` crate) and to `/rosout`
//! (`rcl_interfaces/msg/Log`), as an rcl node's logger does: what `ros2 topic echo /rosout` and
//! rqt_console show.
//!
//! `/rosout` is written reliable, transient-local, keep-last 1000 (rcl's rosout profile), so a
//! console that starts late still gets the recent lines. The logger name is the node's fully
//! qualified name without the leading slash, namespaces joined by dots (`mpc_controller`,
//! `robot1.mpc_controller`), as rcl names it. Lines at `info` and above always go to `/rosout`;
//! `debug` only when the process logger shows it. Only the DDS threads and the caller of
//! [`MpcNode::start`](crate::MpcNode::start) log; the real-time thread never does.

use log::Level;
use ros2_client::builtin_interfaces::Time;
use ros2_client::log::Log;
use ros2_client::Publisher;

/// The `log` target of the node's lines.
pub(crate) const TARGET: &str = "mpc_ros2";

/// `rcl_interfaces/msg/Log` severity of a `log` level (DEBUG 10, INFO 20, WARN 30, ERROR 40).
pub fn severity(level: Level) -> u8 {
    match level {
        Level::Trace | Level::Debug => 10,
        Level::Info => 20,
        Level::Warn => 30,
        Level::Error => 40,
    }
}

/// The rcl logger name of a node: `/robot1/mpc` → `robot1.mpc`.
pub fn logger_name(fqn: &str) -> String {
    fqn.trim_start_matches('/').replace('/', ".")
}

/// Writes the node's log lines to the process log and to `/rosout`.
pub(crate) struct NodeLog {
    publisher: Option<Publisher<Log>>,
    name: String,
}

impl NodeLog {
    pub(crate) fn new(publisher: Option<Publisher<Log>>, fqn: &str) -> Self {
        Self {
            publisher,
            name: logger_name(fqn),
        }
    }

    /// Logs one line (use the [`node_log!`] macro).
    pub(crate) fn log(&self, level: Level, args: std::fmt::Arguments<'_>, file: &str, line: u32) {
        log::log!(target: TARGET, level, "{args}");
        let Some(p) = &self.publisher else { return };
        if level >= Level::Debug && !log::log_enabled!(target: TARGET, level) {
            return;
        }
        let _ = p.publish(Log {
            stamp: Time::now(),
            level: severity(level),
            name: self.name.clone(),
            msg: args.to_string(),
            file: file.to_string(),
            function: String::new(),
            line,
        });
    }
}

/// `node_log!(log, Level::Warn, "format {}", args)`: one line to the process log and `/rosout`.
macro_rules! node_log {
    ($log:expr, $level:expr, $($arg:tt)+) => {
        $log.log($level, format_args!($($arg)+), file!(), line!())
    };
}
pub(crate) use node_log;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_severities_are_rcl_ones() {
        assert_eq!(logger_name("/mpc_controller"), "mpc_controller");
        assert_eq!(logger_name("/robot1/mpc"), "robot1.mpc");
        assert_eq!(severity(Level::Warn), 30);
        assert_eq!(severity(Level::Debug), 10);
    }
}
