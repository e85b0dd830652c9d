//! Property-based fuzzing of what this crate reads from outside: the YAML configuration
//! (`MpcConfig::from_yaml_str`, flat and ros2_control form) and a received diagnostics array
//! (`DiagnosticsLayout::from_array`). Whatever the input, the answer is a value or a typed
//! error — never a panic (proptest reports one as a failure, with the shrunk input) and never
//! an abort (which would take the test process down).

use mpc_config::config::MpcConfig;
use mpc_config::params::PARAMETERS;
use mpc_diagnostics::DiagnosticsLayout;
use proptest::prelude::*;

/// A configuration that parses, the starting point of the mutations.
const VALID: &str = "\
prediction_horizon: 10
dt: 0.01
A_data: [1.0, 0.01, 0.0, 1.0]
B_data: [0.0, 0.01]
Q_diag: [10.0, 1.0]
R_diag: [0.1]
input_lower: [-3.0]
input_upper: [3.0]
input_rate_lower: [-10.0]
input_rate_upper: [10.0]
state_lower: [-1.0, -2.0]
state_upper: [1.0, 2.0]
velocity_indices: [1]
";

/// YAML scalars and small structures, awkward ones included.
fn yaml_value() -> impl Strategy<Value = String> {
    let scalar = prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|f| format!("{f:?}")),
        prop::sample::select(vec![
            ".nan",
            ".inf",
            "-.inf",
            "1e308",
            "-1e308",
            "1e-320",
            "-0.0",
            "0",
            "-1",
            "true",
            "false",
            "~",
            "null",
            "''",
            "\"\"",
            "[]",
            "{}",
            "9223372036854775807",
            "-9223372036854775808",
            "18446744073709551616",
            "0x10",
            "1_000",
            "condensed",
            "sparse",
            "activeset",
            "osqp",
            "dare",
            "scaled_q",
            "none",
        ])
        .prop_map(str::to_string),
        "[a-z_]{0,12}",
    ];
    scalar.prop_recursive(2, 16, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec(("[a-z_]{1,8}", inner), 0..3).prop_map(|kv| {
                let body: Vec<String> = kv.into_iter().map(|(k, v)| format!("{k}: {v}")).collect();
                format!("{{{}}}", body.join(", "))
            }),
        ]
    })
}

/// A declared parameter name, or now and then an undeclared one.
fn key() -> impl Strategy<Value = String> {
    let names: Vec<&str> = PARAMETERS.iter().map(|d| d.name).collect();
    prop_oneof![
        8 => prop::sample::select(names).prop_map(str::to_string),
        1 => "[a-z_]{1,10}",
    ]
}

/// `VALID` with some parameters set to random values (later keys override earlier ones in
/// the mapping only if unique, so duplicates are replaced, not appended).
fn mutated_config() -> impl Strategy<Value = String> {
    prop::collection::vec((key(), yaml_value()), 1..5).prop_map(|changes| {
        let mut lines: Vec<(String, String)> = VALID
            .lines()
            .map(|l| {
                let (k, v) = l.split_once(": ").unwrap();
                (k.to_string(), v.to_string())
            })
            .collect();
        for (k, v) in changes {
            match lines.iter_mut().find(|(name, _)| *name == k) {
                Some(entry) => entry.1 = v,
                None => lines.push((k, v)),
            }
        }
        lines.iter().map(|(k, v)| format!("{k}: {v}\n")).collect()
    })
}

fn ros_form(flat: &str, name: &str) -> String {
    let body: String = flat.lines().map(|l| format!("    {l}\n")).collect();
    format!("{name}:\n  ros__parameters:\n{body}")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_text_is_a_config_or_an_error(text in "(?s).{0,300}") {
        let _ = MpcConfig::from_yaml_str(&text, None);
        let _ = MpcConfig::from_yaml_str(&text, Some("mpc_controller"));
    }

    #[test]
    fn mutated_configs_are_configs_or_errors_naming_a_field(text in mutated_config()) {
        for (yaml, name) in [
            (text.clone(), None),
            (ros_form(&text, "mpc_controller"), Some("mpc_controller")),
            (ros_form(&text, "other"), Some("mpc_controller")),
        ] {
            match MpcConfig::from_yaml_str(&yaml, name) {
                Ok(c) => {
                    prop_assert!((1..=10_000).contains(&c.spec.horizon));
                    prop_assert!(c.dt.is_finite() && c.dt > 0.0);
                    prop_assert_eq!(c.spec.weights.q.len(), c.nx());
                }
                Err(e) => prop_assert!(!e.field.is_empty() && !e.message.is_empty(), "{e}"),
            }
        }
    }

    #[test]
    fn truncated_configs_are_configs_or_errors(cut in 0usize..VALID.len()) {
        let _ = MpcConfig::from_yaml_str(&VALID[..cut], None);
    }

    #[test]
    fn received_diagnostics_arrays_decode_or_are_refused(
        header in (0u32..6, 0u32..6),
        body in prop::collection::vec(any::<f64>(), 0..60),
        raw_header in any::<bool>(),
    ) {
        let mut data = body;
        if !raw_header && data.len() >= 2 {
            data[0] = header.0 as f64;
            data[1] = header.1 as f64;
        }
        match DiagnosticsLayout::from_array(&data) {
            Ok(layout) => {
                prop_assert_eq!(layout.len(), data.len());
                for i in 0..data.len() + 2 {
                    prop_assert_eq!(layout.field_name(i).is_some(), i < data.len());
                }
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}

#[test]
fn the_valid_config_parses() {
    MpcConfig::from_yaml_str(VALID, None).unwrap();
    MpcConfig::from_yaml_str(&ros_form(VALID, "mpc_controller"), Some("mpc_controller")).unwrap();
}
