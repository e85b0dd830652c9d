//! A minimal stderr logger for programs built on this crate (`mpc_controller_node`,
//! `rrbot live`): this project's messages (targets `mpc_*`, `rrbot*`) at the chosen level,
//! RustDDS and ros2-client kept at warnings, every other crate at errors (a plotting library's
//! warnings are not the operator's business).
//!
//! RustDDS's per-peer `No locators for RtpsReaderProxy` warnings are dropped below `debug`:
//! they are harmless (it falls back to the peer's loopback locator and data still flows) and
//! would otherwise flood the terminal on every discovery. After [`shutting_down`], the DDS
//! stack's messages are dropped below `debug` too: tearing down participants makes RustDDS
//! report, at error level, sockets and entities it can no longer remove, which says nothing
//! about the run.

use log::{Level, LevelFilter, Log, Metadata, Record};
use std::sync::atomic::{AtomicBool, Ordering};

static SHUTTING_DOWN: AtomicBool = AtomicBool::new(false);

/// Tells the logger that the program is tearing its DDS nodes down: from now on RustDDS's and
/// ros2-client's messages are shown only at `debug`.
pub fn shutting_down() {
    SHUTTING_DOWN.store(true, Ordering::Relaxed);
}

struct StderrLogger {
    level: LevelFilter,
    prefix: String,
}

const NOISE: &str = "No locators for RtpsReaderProxy";

fn from_dds_stack(target: &str) -> bool {
    target.starts_with("rustdds") || target.starts_with("ros2_client")
}

impl Log for StderrLogger {
    fn enabled(&self, m: &Metadata<'_>) -> bool {
        if self.level == LevelFilter::Off {
            return false;
        }
        if from_dds_stack(m.target()) {
            if SHUTTING_DOWN.load(Ordering::Relaxed) {
                return self.level >= LevelFilter::Debug;
            }
            return m.level() <= Level::Warn.min(self.level.to_level().unwrap_or(Level::Error));
        }
        if !(m.target().starts_with("mpc_") || m.target().starts_with("rrbot")) {
            return m.level() <= Level::Error.min(self.level.to_level().unwrap_or(Level::Error));
        }
        m.level() <= self.level
    }

    fn log(&self, r: &Record<'_>) {
        if !self.enabled(r.metadata()) {
            return;
        }
        let noise = r.target().starts_with("rustdds")
            && self.level < LevelFilter::Debug
            && r.args().as_str().map_or_else(
                || r.args().to_string().contains(NOISE),
                |s| s.contains(NOISE),
            );
        if !noise {
            eprintln!(
                "{}[{}] {}: {}",
                self.prefix,
                r.level(),
                r.target(),
                r.args()
            );
        }
    }

    fn flush(&self) {}
}

/// Parses a log level name (`error`, `warn`, `info`, `debug`, `trace`, `off`, in any case);
/// `Err` says what was expected.
pub fn parse_level(s: &str) -> Result<LevelFilter, String> {
    s.parse()
        .map_err(|_| format!("expected error|warn|info|debug|trace|off, got `{s}`"))
}

/// Installs the logger for the whole process, every line starting with `prefix` (may be
/// empty). Fails if a logger is already installed. Allocates the logger once (it lives for
/// the process); each line is formatted and written to stderr on the logging thread.
pub fn init(level: LevelFilter, prefix: &str) -> Result<(), String> {
    let logger = Box::leak(Box::new(StderrLogger {
        level,
        prefix: prefix.to_string(),
    }));
    log::set_logger(logger).map_err(|e| format!("installing the logger: {e}"))?;
    log::set_max_level(level.max(LevelFilter::Warn));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_parse_and_the_dds_stack_stays_at_warnings() {
        assert_eq!(parse_level("debug").unwrap(), LevelFilter::Debug);
        assert!(parse_level("loud").unwrap_err().contains("`loud`"));
        let l = StderrLogger {
            level: LevelFilter::Info,
            prefix: String::new(),
        };
        let meta = |target, level| Metadata::builder().target(target).level(level).build();
        assert!(l.enabled(&meta("mpc_ros2", Level::Info)));
        assert!(!l.enabled(&meta("rustdds::rtps", Level::Info)));
        assert!(l.enabled(&meta("rustdds::rtps", Level::Warn)));
        assert!(!l.enabled(&meta("usvg::parser", Level::Warn)));
        assert!(l.enabled(&meta("usvg::parser", Level::Error)));
    }
}
