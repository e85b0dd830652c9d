//! The metrics table as aligned plain text and as Markdown.

use crate::metrics::RunMetrics;
use crate::report::Report;

const HEADERS: [&str; 13] = [
    "run",
    "cycles",
    "optimal %",
    "mean solve µs",
    "P95 solve µs",
    "mean cycle µs",
    "iters",
    "deadline miss %",
    "pos RMS",
    "holds",
    "approx",
    "max slack",
    "gate",
];

/// Slack values span many decades: plain for 0 and ≥ 0.01, scientific below.
fn slack(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if v.abs() >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    }
}

fn row(m: &RunMetrics, gate: &str) -> Vec<String> {
    vec![
        m.name.clone(),
        m.cycles.to_string(),
        format!("{:.2}", 100.0 * m.optimal_rate),
        format!("{:.1}", m.mean_solve_us),
        format!("{:.1}", m.p95_solve_us),
        format!("{:.1}", m.mean_cycle_us),
        format!("{:.1}", m.mean_iterations),
        format!("{:.2}", 100.0 * m.deadline_miss_rate),
        format!("{:.5}", m.position_rms),
        m.hold_cycles.to_string(),
        m.approximate_cycles.to_string(),
        slack(m.max_slack),
        gate.to_string(),
    ]
}

fn rows(report: &Report) -> Vec<Vec<String>> {
    let pct = 100.0 * report.gate.max_failed_rate;
    let mut rows: Vec<Vec<String>> = report
        .runs
        .iter()
        .zip(&report.clean)
        .map(|(m, clean)| {
            let verdict = if *clean {
                "clean".to_string()
            } else {
                format!("FAIL {:.1}% failed", 100.0 * m.failed_rate)
            };
            row(m, &verdict)
        })
        .collect();
    let runs = |m: &RunMetrics| match m.runs {
        1 => "1 run".to_string(),
        n => format!("{n} runs"),
    };
    rows.push(row(&report.aggregate, &runs(&report.aggregate)));
    match &report.clean_aggregate {
        Some(c) => rows.push(row(c, &format!("{}, ≤{pct:.0}% failed", runs(c)))),
        None => {
            let mut r = vec![String::new(); HEADERS.len()];
            r[0] = "clean aggregate".to_string();
            r[HEADERS.len() - 1] = format!("no run ≤{pct:.0}% failed");
            rows.push(r);
        }
    }
    rows
}

/// Plain-text table, columns aligned (text left, numbers right), one line per run, then the
/// aggregate and the clean aggregate below a rule.
pub fn text_table(report: &Report) -> String {
    let rows = rows(report);
    let width = |c: usize| {
        rows.iter()
            .map(|r| r[c].chars().count())
            .chain([HEADERS[c].chars().count()])
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..HEADERS.len()).map(width).collect();
    let left = |c: usize| c == 0 || c == HEADERS.len() - 1;
    let line = |cells: &[String]| {
        let parts: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(c, s)| {
                let pad = widths[c].saturating_sub(s.chars().count());
                if left(c) {
                    format!("{s}{}", " ".repeat(pad))
                } else {
                    format!("{}{s}", " ".repeat(pad))
                }
            })
            .collect();
        parts.join("  ").trim_end().to_string()
    };
    let header: Vec<String> = HEADERS.iter().map(|h| h.to_string()).collect();
    let rule = "-".repeat(widths.iter().sum::<usize>() + 2 * (widths.len() - 1));
    let mut out = vec![line(&header), rule.clone()];
    let n_runs = report.runs.len();
    out.extend(rows[..n_runs].iter().map(|r| line(r)));
    out.push(rule);
    out.extend(rows[n_runs..].iter().map(|r| line(r)));
    out.join("\n") + "\n"
}

/// Markdown (GitHub) table, same rows as [`text_table`], aggregates in bold.
pub fn markdown_table(report: &Report) -> String {
    let rows = rows(report);
    let mut out = format!("| {} |\n", HEADERS.join(" | "));
    let align: Vec<&str> = (0..HEADERS.len())
        .map(|c| {
            if c == 0 || c == HEADERS.len() - 1 {
                ":---"
            } else {
                "---:"
            }
        })
        .collect();
    out += &format!("| {} |\n", align.join(" | "));
    let n_runs = report.runs.len();
    for (i, r) in rows.iter().enumerate() {
        let cells: Vec<String> = r
            .iter()
            .map(|s| {
                let s = s.replace('|', "\\|");
                if i >= n_runs && !s.is_empty() {
                    format!("**{s}**")
                } else {
                    s
                }
            })
            .collect();
        out += &format!("| {} |\n", cells.join(" | "));
    }
    out
}
