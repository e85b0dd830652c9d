//! The verdict and the output of an allocation test that is its own `main` (`harness = false`,
//! because an allocation counter counts per thread and inside its `measure` only): each check
//! passes when nothing was allocated and nothing freed in what it measured.
//!
//! The counts come from whatever counter the test links (the workspace uses
//! `allocation-counter`: `count_total` is the allocations made, `count_current` the
//! allocations minus the frees); this module depends on nothing but `std`, so linking the kit
//! does not install a global allocator.
//!
//! ```no_run
//! use mpc_traits::conformance::allocation_report::AllocationReport;
//! let mut report = AllocationReport::new();
//! // let stats = allocation_counter::measure(|| { /* the real-time calls */ });
//! // report.check("update_allocates_nothing::rrbot", stats.count_total, stats.count_current, &stats);
//! report.check("nothing_measured", 0, 0, &"no counts");
//! report.finish(); // prints libtest's summary line; exits with 1 when a check failed
//! ```

use std::fmt::Debug;

/// The checks run so far: how many passed and failed.
#[derive(Debug, Default)]
pub struct AllocationReport {
    passed: usize,
    failed: usize,
}

impl AllocationReport {
    /// An empty report.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records the check `name`: it passes when `allocations` (allocations made) and
    /// `not_freed` (allocations minus frees) are both zero. Prints libtest's
    /// `test NAME ... ok` / `FAILED` line, and `detail` (the counter's whole record) below a
    /// failure. Returns whether it passed.
    pub fn check(
        &mut self,
        name: &str,
        allocations: u64,
        not_freed: i64,
        detail: &dyn Debug,
    ) -> bool {
        let ok = allocations == 0 && not_freed == 0;
        println!("test {name} ... {}", if ok { "ok" } else { "FAILED" });
        if ok {
            self.passed += 1;
        } else {
            println!("  {detail:?}");
            self.failed += 1;
        }
        ok
    }

    /// How many checks failed so far.
    pub fn failed(&self) -> usize {
        self.failed
    }

    /// Prints libtest's `test result:` line and exits the process with status 1 when any
    /// check failed (returns otherwise), so `cargo test` reports the binary as failed.
    pub fn finish(self) {
        println!(
            "\ntest result: {}. {} passed; {} failed; 0 ignored; 0 measured; 0 filtered out\n",
            if self.failed == 0 { "ok" } else { "FAILED" },
            self.passed,
            self.failed
        );
        if self.failed > 0 {
            std::process::exit(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_passes_only_when_nothing_was_allocated_or_left_unfreed() {
        let mut report = AllocationReport::new();
        assert!(report.check("clean", 0, 0, &()));
        assert!(!report.check("allocated_and_freed", 2, 0, &()));
        assert!(!report.check("freed_what_it_did_not_allocate", 0, -1, &()));
        assert_eq!((report.passed, report.failed()), (1, 2));
    }
}
