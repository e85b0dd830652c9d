//! Property-based fuzzing of the command line: random argv, built from every subcommand,
//! flag and value the parser declares (read from clap's own description, so new flags are
//! covered without editing this file) mixed with junk, is parsed or refused with a clap
//! error — never a panic. Only parsing runs.

use super::Cli;
use clap::{CommandFactory, Parser};
use proptest::prelude::*;

/// Every token the parser knows: subcommand names, `--long` and `-s` flags, possible values.
fn vocabulary() -> Vec<String> {
    let root = Cli::command();
    let mut words = vec![
        "--help".to_string(),
        "--version".to_string(),
        "-h".to_string(),
    ];
    let mut commands = vec![root.clone()];
    commands.extend(root.get_subcommands().cloned());
    for c in &commands {
        words.push(c.get_name().to_string());
        for a in c.get_arguments() {
            if let Some(l) = a.get_long() {
                words.push(format!("--{l}"));
                words.push(format!("--{l}="));
            }
            if let Some(s) = a.get_short() {
                words.push(format!("-{s}"));
            }
            for v in a.get_possible_values() {
                words.push(v.get_name().to_string());
            }
        }
    }
    words.sort();
    words.dedup();
    words
}

fn token(vocabulary: Vec<String>) -> impl Strategy<Value = String> {
    prop_oneof![
        6 => prop::sample::select(vocabulary),
        2 => prop::sample::select(vec![
            "0", "-1", "1e308", "nan", "inf", "-inf", "1,2,3,4", "0.1,,0", ",", "", "--", "-",
            "tracking", "seed", "activeset", "clarabel", "osqp", "sparse", "condensed",
            "/nonexistent/file.yaml", "18446744073709551616",
        ])
        .prop_map(str::to_string),
        1 => any::<f64>().prop_map(|f| f.to_string()),
        1 => "\\PC{0,12}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_argv_parses_or_is_a_clap_error(
        args in prop::collection::vec(token(vocabulary()), 0..8)
    ) {
        let argv = std::iter::once("rrbot".to_string()).chain(args);
        if let Err(e) = Cli::try_parse_from(argv) {
            // Rendering the message (usage, suggestions) must not panic either.
            let _ = e.render().to_string();
        }
    }
}

#[test]
fn the_command_definition_is_consistent() {
    Cli::command().debug_assert();
    assert!(vocabulary().iter().any(|w| w == "solve"));
}
