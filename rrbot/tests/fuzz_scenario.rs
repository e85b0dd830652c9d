//! Property-based fuzzing of the scenario parser (`rrbot::scenario::from_yaml_str`) and of the
//! command-line overrides applied to it: whatever the text or the numbers, a scenario or a
//! typed `ScenarioError` — never a panic, never an abort. Only parsing and validation run (no
//! solver is built), so the cases are cheap.

use mpc_sim::scenario::{Origin, Overrides, Scenario};
use mpc_sim::solve::solve_once;
use proptest::prelude::*;
use rrbot::preset::BUILTIN;
use rrbot::scenario;

fn tracking() -> &'static str {
    BUILTIN.iter().find(|(n, _)| *n == "tracking").unwrap().1
}

fn parse(text: &str, o: &Overrides) -> Result<Scenario, String> {
    scenario::from_yaml_str("fuzz", Origin::Builtin("fuzz".into()), text, o)
        .map_err(|e| e.to_string())
}

/// Byte ranges of the numbers in `text` (the values worth replacing).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_') {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'.' || b[i] == b'-') {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    spans
}

fn junk_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|f| format!("{f:?}")),
        any::<i64>().prop_map(|i| i.to_string()),
        prop::sample::select(vec![
            ".nan",
            ".inf",
            "-.inf",
            "0",
            "-0.0",
            "1e308",
            "1e-320",
            "-1",
            "100000",
            "10000",
            "0.0001",
            "[]",
            "[1, 2]",
            "{}",
            "~",
            "abc",
            "''",
            "18446744073709551616",
        ])
        .prop_map(str::to_string),
    ]
}

/// The tracking scenario with some of its numbers replaced.
fn mutated_tracking() -> impl Strategy<Value = String> {
    let spans = number_spans(tracking());
    let n = spans.len();
    prop::collection::vec((0..n, junk_value()), 1..5).prop_map(move |changes| {
        let mut picks: Vec<(usize, String)> = changes;
        picks.sort_by_key(|p| std::cmp::Reverse(p.0));
        picks.dedup_by_key(|p| p.0);
        let mut text = tracking().to_string();
        for (k, v) in picks {
            let (s, e) = spans[k];
            text.replace_range(s..e, &v);
        }
        text
    })
}

fn finite_or_not() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        prop::sample::select(vec![
            0.0,
            -1.0,
            1e-9,
            1e9,
            1e300,
            f64::NAN,
            f64::INFINITY,
            100.0,
            333.0
        ]),
    ]
}

fn overrides() -> impl Strategy<Value = Overrides> {
    (
        prop::option::of(finite_or_not()),
        prop::option::of(finite_or_not()),
        prop::option::of(finite_or_not()),
        prop::option::of(finite_or_not()),
        prop::option::of(prop::collection::vec(finite_or_not(), 0..6)),
    )
        .prop_map(
            |(duration, rate, amplitude, frequency, initial_state)| Overrides {
                duration,
                rate,
                amplitude,
                frequency,
                initial_state,
                ..Default::default()
            },
        )
}

/// What a parsed scenario promises the simulation (its derived quantities must not panic).
fn check(s: &Scenario) {
    let _ = (
        s.cycles(),
        s.physics_steps_per_cycle(),
        s.period_ns(),
        s.physics_step_ns(),
    );
    assert!(s.update_rate.is_finite() && s.update_rate > 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_text_is_a_scenario_or_an_error(text in "(?s).{0,300}") {
        let _ = parse(&text, &Overrides::default());
    }

    #[test]
    fn truncated_scenarios_are_errors_or_scenarios(cut in 0usize..4000) {
        let t = tracking();
        let mut cut = cut.min(t.len());
        while !t.is_char_boundary(cut) {
            cut -= 1;
        }
        if let Ok(s) = parse(&t[..cut], &Overrides::default()) {
            check(&s);
        }
    }

    #[test]
    fn mutated_numbers_are_scenarios_or_errors(text in mutated_tracking()) {
        if let Ok(s) = parse(&text, &Overrides::default()) {
            check(&s);
        }
    }

    #[test]
    fn command_line_overrides_are_scenarios_or_errors(o in overrides()) {
        if let Ok(s) = parse(tracking(), &o) {
            check(&s);
        }
    }
}

/// A vector of `nx`-ish or `N·nx`-ish length (the lengths `rrbot solve` accepts, and others).
fn vector(lengths: Vec<usize>) -> impl Strategy<Value = Vec<f64>> {
    prop::sample::select(lengths).prop_flat_map(|n| {
        prop::collection::vec(prop_oneof![4 => -1.0f64..1.0, 1 => finite_or_not()], n)
    })
}

proptest! {
    // Each case builds the controller's solver: fewer cases.
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn one_cycle_inputs_solve_or_are_refused(
        x0 in vector(vec![0, 3, 4, 5]),
        reference in vector(vec![0, 4, 79, 80, 81]),
        u_prev in vector(vec![0, 1, 2, 3]),
    ) {
        let s = scenario::builtin("tracking", &Overrides::default()).unwrap();
        if let Ok(report) = solve_once(&s, &x0, &reference, &u_prev) {
            // A NaN never reaches a command.
            prop_assert!(report.u0.iter().all(|v| v.is_finite()), "{:?}", report.u0);
        }
    }
}

#[test]
fn the_number_spans_cover_the_scenario_s_values() {
    let spans = number_spans(tracking());
    let values: Vec<&str> = spans.iter().map(|&(s, e)| &tracking()[s..e]).collect();
    assert!(
        values.contains(&"20") && values.contains(&"0.01") && values.contains(&"-3.10"),
        "{values:?}"
    );
}
