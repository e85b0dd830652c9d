//! A bag of the diagnostics layout before the feedback and preparation times were appended
//! (32 values for the RRBot) is still read: every metric from the fields it has, and an
//! appended field reads as an empty column instead of out of bounds.

use mpc_diagnostics::{Diagnostics, TailField};
use mpc_report::{Report, ReportOptions, RunData};

#[test]
fn an_older_layout_reads_without_the_appended_fields() {
    let arrays: Vec<Vec<f64>> = (0..5)
        .map(|k| {
            let mut d = Diagnostics::new(4, 2);
            d.set_solver(10.0, 3, true);
            d.set(TailField::CycleIndex, k as f64);
            d.set(TailField::FeedbackTimeUs, 99.0);
            d.as_slice()[..32].to_vec()
        })
        .collect();
    let run = RunData::from_arrays(
        "old",
        arrays
            .iter()
            .enumerate()
            .map(|(k, a)| (k as u64 * 10_000_000, a.as_slice())),
    )
    .unwrap();
    assert_eq!(run.layout().len(), 32);
    assert_eq!(run.tail_column(TailField::CycleIndex).count(), 5);
    assert_eq!(run.tail_column(TailField::FeedbackTimeUs).count(), 0);
    assert_eq!(run.tail_column(TailField::PreparationTimeUs).count(), 0);
    let report = Report::new(&[run], &ReportOptions::default()).unwrap();
    assert_eq!(report.aggregate.cycles, 5);
}
