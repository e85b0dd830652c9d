//! Configuration bounds against the URDF limits.
// Angles near ±π (3.14, 3.14159) are the point of these tests, not approximations of π.
#![allow(clippy::approx_constant)]

mod common;
use common::*;
use model_urdf::validate::{check_bounds, has_errors, BoundsCheck, Severity};
use model_urdf::{Chain, Finding};

fn chain() -> Chain {
    Chain::from_urdf_str(RRBOT_URDF).unwrap()
}

/// The default controller's bounds: ±3.10 rad hard, ±5 rad/s soft, ±3 N m.
fn default_check<'a>(x0: Option<&'a [f64]>) -> BoundsCheck<'a, &'a str> {
    BoundsCheck {
        joints: &["joint1", "joint2"],
        state_lower: &[-3.10, -5.0, -3.10, -5.0],
        state_upper: &[3.10, 5.0, 3.10, 5.0],
        input_lower: &[-3.0, -3.0],
        input_upper: &[3.0, 3.0],
        soft_state_indices: &[1, 3],
        initial_state: x0,
    }
}

fn fields(f: &[Finding], severity: Severity) -> Vec<&str> {
    f.iter()
        .filter(|f| f.severity == severity)
        .map(|f| f.field.as_str())
        .collect()
}

#[test]
fn the_default_configuration_is_clean() {
    let f = check_bounds(&chain(), &default_check(Some(&[0.0, 0.0, 0.0, 0.0])));
    assert!(f.is_empty(), "{f:?}");
}

#[test]
fn the_originals_infeasible_start_is_caught() {
    // ±2.5 rad hard bounds, start near π.
    let mut cfg = default_check(Some(&[3.14, 0.0, -3.1, 0.0]));
    cfg.state_lower = &[-2.5, -5.0, -2.5, -5.0];
    cfg.state_upper = &[2.5, 5.0, 2.5, 5.0];
    let f = check_bounds(&chain(), &cfg);
    assert_eq!(
        fields(&f, Severity::Error),
        ["initial_state[0]", "initial_state[2]"]
    );
    assert!(
        f[0].message.contains("first QP would be infeasible"),
        "{}",
        f[0]
    );
    assert!(has_errors(&f));
}

#[test]
fn a_soft_bound_violation_at_start_is_only_a_warning() {
    let f = check_bounds(&chain(), &default_check(Some(&[0.0, 6.0, 0.0, 0.0])));
    assert_eq!(fields(&f, Severity::Warning), ["initial_state[1]"]);
    assert!(!has_errors(&f));
}

#[test]
fn bounds_beyond_the_urdf_limits() {
    let cfg = BoundsCheck {
        state_lower: &[-3.2, -6.0, -3.10, -5.0],
        state_upper: &[3.10, 5.0, f64::INFINITY, 5.5],
        input_lower: &[-3.0, -4.0],
        input_upper: &[3.5, 3.0],
        ..default_check(Some(&[3.14159, 0.0, 0.0, 0.0]))
    };
    let f = check_bounds(&chain(), &cfg);
    assert_eq!(
        fields(&f, Severity::Error),
        [
            "state_lower[0]",
            "input_upper[0]",
            "state_upper[2]",
            "input_lower[1]",
            "initial_state[0]"
        ],
        "{f:#?}"
    );
    assert_eq!(
        fields(&f, Severity::Warning),
        ["state_lower[1]", "state_upper[3]"]
    );
    let effort = f.iter().find(|f| f.field == "input_upper[0]").unwrap();
    assert_eq!(
        effort.to_string(),
        "error: `input_upper[0]`: 3.5 N m is beyond `joint1`'s URDF effort limit ±3 N m: the \
         drive saturates there and the MPC would plan with efforts it cannot get"
    );
    let pos = f.iter().find(|f| f.field == "state_lower[0]").unwrap();
    assert!(
        pos.message
            .contains("below its URDF lower limit -3.14159 rad"),
        "{pos}"
    );
}

#[test]
fn wrong_joints_and_shapes() {
    let f = check_bounds(
        &chain(),
        &BoundsCheck {
            joints: &["joint1", "elbow"],
            ..default_check(None)
        },
    );
    assert_eq!(fields(&f, Severity::Error), ["joints[1]"]);
    assert!(f[0].message.contains("[joint1, joint2]"));

    let f = check_bounds(
        &chain(),
        &BoundsCheck {
            joints: &["joint2", "joint1"],
            ..default_check(None)
        },
    );
    assert_eq!(fields(&f, Severity::Error), ["joints"]);

    let f = check_bounds(
        &chain(),
        &BoundsCheck {
            joints: &["joint1", "joint1"],
            ..default_check(None)
        },
    );
    assert_eq!(fields(&f, Severity::Error), ["joints[1]"]);

    let f = check_bounds(
        &chain(),
        &BoundsCheck {
            state_lower: &[-3.0, -5.0],
            input_upper: &[f64::NAN, 3.0],
            ..default_check(Some(&[0.0; 3]))
        },
    );
    assert_eq!(
        fields(&f, Severity::Error),
        ["state_lower", "input_upper[0]", "initial_state"]
    );
    assert_eq!(
        f[0].message,
        "expected 4 values (two per joint: position, velocity), got 2"
    );

    let f = check_bounds(
        &chain(),
        &BoundsCheck {
            state_lower: &[1.0, -5.0, -3.0, -5.0],
            state_upper: &[0.5, 5.0, 3.0, 5.0],
            ..default_check(None)
        },
    );
    assert_eq!(fields(&f, Severity::Error), ["state_lower[0]"]);
}

#[test]
fn missing_urdf_effort_limit_is_a_warning() {
    let text = RRBOT_URDF.replacen(r#"effort="3" velocity="5""#, r#"velocity="5""#, 1);
    let chain = Chain::from_urdf_str(&text).unwrap();
    assert_eq!(chain.joints[0].limits.effort, None);
    let f = check_bounds(&chain, &default_check(None));
    assert_eq!(fields(&f, Severity::Warning), ["input_upper[0]"]);
}
