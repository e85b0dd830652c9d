//! Checks a controller configuration against the robot description before the first cycle.
//!
//! The controller's bounds live in its YAML, the hardware's limits in the URDF; nothing ties
//! them together unless someone compares them. [`check_bounds`] does, and reports every
//! mismatch as a [`Finding`] (an error or a warning, naming the configuration field):
//!
//! | check | severity |
//! |---|---|
//! | joint names unknown, repeated, missing or in another order than the URDF chain | error |
//! | a bound list or the initial state with the wrong length, or a NaN | error |
//! | a lower bound above its upper bound | error |
//! | position bounds outside the URDF position limits | error |
//! | effort bounds beyond the URDF effort limit (the drive would saturate unseen) | error |
//! | the initial state outside a **hard** state bound (the first QP is infeasible) | error |
//! | the initial position outside the URDF position limits | error |
//! | velocity bounds beyond the URDF velocity limit | warning |
//! | the initial state outside a **soft** state bound (the first cycles use slack) | warning |
//! | the URDF states no effort limit, so the effort bounds cannot be checked | warning |
//!
//! An RRBot started near ±3.14 rad with ±2.5 rad hard position bounds makes the very first
//! QP infeasible; here that is an error at configure time:
//!
//! ```
//! # let urdf = include_str!("../../rrbot/description/rrbot.urdf");
//! # let chain = model_urdf::Chain::from_urdf_str(urdf).unwrap();
//! use model_urdf::validate::{check_bounds, BoundsCheck, Severity};
//! let findings = check_bounds(&chain, &BoundsCheck {
//!     joints: &["joint1", "joint2"],
//!     state_lower: &[-2.5, -5.0, -2.5, -5.0],
//!     state_upper: &[2.5, 5.0, 2.5, 5.0],
//!     input_lower: &[-3.0, -3.0],
//!     input_upper: &[3.0, 3.0],
//!     soft_state_indices: &[1, 3],
//!     initial_state: Some(&[3.14, 0.0, 0.0, 0.0]),
//! });
//! assert_eq!(findings.len(), 1);
//! assert_eq!(findings[0].severity, Severity::Error);
//! assert_eq!(findings[0].field, "initial_state[0]");
//! ```

use crate::chain::{Chain, ChainJoint};
use std::fmt;

/// How serious a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Works, but probably not as intended.
    Warning,
    /// Must be fixed before running.
    Error,
}

/// One problem found in a configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// Error or warning.
    pub severity: Severity,
    /// The configuration field at fault, as written in the YAML (`state_lower[2]`, `joints`).
    pub field: String,
    /// What is wrong and what would be right.
    pub message: String,
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let level = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{level}: `{}`: {}", self.field, self.message)
    }
}

/// True if any finding is an error. `O(findings)`, no allocation.
pub fn has_errors(findings: &[Finding]) -> bool {
    findings.iter().any(|f| f.severity == Severity::Error)
}

/// The configuration values to check, as plain slices (independent of any config type).
///
/// The state is interleaved per joint, `[q₁, q̇₁, q₂, q̇₂, …]`; inputs are joint efforts.
#[derive(Debug, Clone, Copy)]
pub struct BoundsCheck<'a, S: AsRef<str>> {
    /// The controlled joints' names, in the controller's order.
    pub joints: &'a [S],
    /// Lower state bounds, `2 × joints` (−∞ allowed).
    pub state_lower: &'a [f64],
    /// Upper state bounds, `2 × joints` (+∞ allowed).
    pub state_upper: &'a [f64],
    /// Lower effort bounds, one per joint.
    pub input_lower: &'a [f64],
    /// Upper effort bounds, one per joint.
    pub input_upper: &'a [f64],
    /// Indices of the state bounds that are soft (may be violated at a cost).
    pub soft_state_indices: &'a [usize],
    /// The state the controller is expected to start from, if known.
    pub initial_state: Option<&'a [f64]>,
}

struct Report(Vec<Finding>);

impl Report {
    fn push(&mut self, severity: Severity, field: impl Into<String>, message: impl Into<String>) {
        self.0.push(Finding {
            severity,
            field: field.into(),
            message: message.into(),
        });
    }
    fn error(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.push(Severity::Error, field, message);
    }
    fn warning(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.push(Severity::Warning, field, message);
    }
}

/// Units of a joint's position, velocity and effort.
fn units(j: &ChainJoint) -> (&'static str, &'static str, &'static str) {
    if j.kind.is_rotational() {
        ("rad", "rad/s", "N m")
    } else {
        ("m", "m/s", "N")
    }
}

fn above(x: f64, limit: f64) -> bool {
    x > limit + 1e-9 * limit.abs().max(1.0)
}

fn below(x: f64, limit: f64) -> bool {
    x < limit - 1e-9 * limit.abs().max(1.0)
}

/// Checks a list's length and that it holds no NaN; reports and returns false if not.
fn usable(report: &mut Report, field: &str, values: &[f64], expected: usize, shape: &str) -> bool {
    if values.len() != expected {
        report.error(
            field,
            format!("expected {expected} values ({shape}), got {}", values.len()),
        );
        return false;
    }
    if let Some(i) = values.iter().position(|x| x.is_nan()) {
        report.error(format!("{field}[{i}]"), "is NaN");
        return false;
    }
    true
}

/// Compares the configuration with the chain's limits. See the [module docs](self) for the
/// list of checks. An empty result means nothing to report. Never fails or panics: every
/// problem is a finding. Allocates (the findings and their messages); `O(n (n + m + s))` for
/// `n` configured joints, `m` chain joints and `s` soft indices.
pub fn check_bounds<S: AsRef<str>>(chain: &Chain, cfg: &BoundsCheck<'_, S>) -> Vec<Finding> {
    let mut r = Report(Vec::new());
    let names: Vec<&str> = cfg.joints.iter().map(AsRef::as_ref).collect();
    let index = match_joints(&mut r, chain, &names);

    let n = names.len();
    let state_shape = "two per joint: position, velocity";
    let ok = Usable {
        state_lower: usable(&mut r, "state_lower", cfg.state_lower, 2 * n, state_shape),
        state_upper: usable(&mut r, "state_upper", cfg.state_upper, 2 * n, state_shape),
        input_lower: usable(&mut r, "input_lower", cfg.input_lower, n, "one per joint"),
        input_upper: usable(&mut r, "input_upper", cfg.input_upper, n, "one per joint"),
    };
    let x0 = cfg
        .initial_state
        .filter(|x0| usable(&mut r, "initial_state", x0, 2 * n, state_shape));

    check_intervals(&mut r, cfg, ok, n);
    for (k, i) in index.iter().enumerate() {
        let Some(i) = *i else { continue };
        let joint = &chain.joints[i];
        check_positions(&mut r, cfg, ok, joint, k);
        check_velocities(&mut r, cfg, ok, joint, k);
        check_efforts(&mut r, cfg, ok, joint, k);
        if let Some(x0) = x0 {
            check_initial_position(&mut r, joint, k, x0);
        }
    }
    if let (Some(x0), true, true) = (x0, ok.state_lower, ok.state_upper) {
        check_initial_state(&mut r, cfg, x0);
    }
    r.0
}

/// Which bound lists have the right length and no NaN (the per-joint checks read only those).
#[derive(Debug, Clone, Copy)]
struct Usable {
    state_lower: bool,
    state_upper: bool,
    input_lower: bool,
    input_upper: bool,
}

/// Joint names → chain indices (`None` for a name the chain does not have), reporting unknown,
/// duplicate and misordered joints.
fn match_joints(r: &mut Report, chain: &Chain, names: &[&str]) -> Vec<Option<usize>> {
    let known: Vec<&str> = chain.joint_names();
    let mut index: Vec<Option<usize>> = Vec::with_capacity(names.len());
    let mut duplicates = false;
    for (k, name) in names.iter().enumerate() {
        let i = known.iter().position(|j| j == name);
        if i.is_none() {
            r.error(
                format!("joints[{k}]"),
                format!(
                    "joint `{name}` is not a moving joint of URDF robot `{}` (its joints: [{}])",
                    chain.robot_name,
                    known.join(", ")
                ),
            );
        } else if names[..k].contains(name) {
            duplicates = true;
            r.error(
                format!("joints[{k}]"),
                format!("joint `{name}` is listed twice"),
            );
        }
        index.push(i);
    }
    if names.is_empty() {
        r.error(
            "joints",
            format!("no joints given; the URDF chain has [{}]", known.join(", ")),
        );
    } else if names != known && !duplicates && index.iter().all(Option::is_some) {
        r.error(
            "joints",
            format!(
                "the joints [{}] are not the URDF chain [{}] in its order; the model's states \
                 and inputs follow the chain, so list exactly its joints, root first",
                names.join(", "),
                known.join(", ")
            ),
        );
    }
    index
}

/// Every lower bound at most its upper bound.
fn check_intervals<S: AsRef<str>>(r: &mut Report, c: &BoundsCheck<'_, S>, ok: Usable, n: usize) {
    if ok.state_lower && ok.state_upper {
        for s in 0..2 * n {
            let (lo, hi) = (c.state_lower[s], c.state_upper[s]);
            if lo > hi {
                r.error(
                    format!("state_lower[{s}]"),
                    format!("lower bound {lo} is above the upper bound state_upper[{s}] = {hi}"),
                );
            }
        }
    }
    if ok.input_lower && ok.input_upper {
        for k in 0..n {
            let (lo, hi) = (c.input_lower[k], c.input_upper[k]);
            if lo > hi {
                r.error(
                    format!("input_lower[{k}]"),
                    format!("lower bound {lo} is above the upper bound input_upper[{k}] = {hi}"),
                );
            }
        }
    }
}

/// Position bounds within the URDF's joint limits.
fn check_positions<S: AsRef<str>>(
    r: &mut Report,
    c: &BoundsCheck<'_, S>,
    ok: Usable,
    j: &ChainJoint,
    k: usize,
) {
    let (pu, _, _) = units(j);
    let name = &j.name;
    let p = 2 * k;
    if ok.state_lower {
        if let Some(l) = j.limits.lower {
            let x = c.state_lower[p];
            if below(x, l) {
                r.error(
                    format!("state_lower[{p}]"),
                    format!("{x} {pu} lets `{name}` go below its URDF lower limit {l} {pu}"),
                );
            }
        }
    }
    if ok.state_upper {
        if let Some(u) = j.limits.upper {
            let x = c.state_upper[p];
            if above(x, u) {
                r.error(
                    format!("state_upper[{p}]"),
                    format!("{x} {pu} lets `{name}` go above its URDF upper limit {u} {pu}"),
                );
            }
        }
    }
}

/// Velocity bounds beyond the URDF's velocity limit (a warning: the limit is the drive's).
fn check_velocities<S: AsRef<str>>(
    r: &mut Report,
    c: &BoundsCheck<'_, S>,
    ok: Usable,
    j: &ChainJoint,
    k: usize,
) {
    let (_, vu, _) = units(j);
    let name = &j.name;
    let v = 2 * k + 1;
    if let Some(vmax) = j.limits.velocity {
        if ok.state_lower && below(c.state_lower[v], -vmax) {
            r.warning(
                format!("state_lower[{v}]"),
                format!(
                    "{} {vu} is beyond `{name}`'s URDF velocity limit {vmax} {vu}",
                    c.state_lower[v]
                ),
            );
        }
        if ok.state_upper && above(c.state_upper[v], vmax) {
            r.warning(
                format!("state_upper[{v}]"),
                format!(
                    "{} {vu} is beyond `{name}`'s URDF velocity limit {vmax} {vu}",
                    c.state_upper[v]
                ),
            );
        }
    }
}

/// Effort bounds within the URDF's effort limit.
fn check_efforts<S: AsRef<str>>(
    r: &mut Report,
    c: &BoundsCheck<'_, S>,
    ok: Usable,
    j: &ChainJoint,
    k: usize,
) {
    let (_, _, eu) = units(j);
    let name = &j.name;
    match j.limits.effort {
        Some(emax) => {
            let saturates = "the drive saturates there and the MPC would plan with \
                             efforts it cannot get";
            if ok.input_lower && below(c.input_lower[k], -emax) {
                r.error(
                    format!("input_lower[{k}]"),
                    format!(
                        "{} {eu} is beyond `{name}`'s URDF effort limit ±{emax} {eu}: {saturates}",
                        c.input_lower[k]
                    ),
                );
            }
            if ok.input_upper && above(c.input_upper[k], emax) {
                r.error(
                    format!("input_upper[{k}]"),
                    format!(
                        "{} {eu} is beyond `{name}`'s URDF effort limit ±{emax} {eu}: {saturates}",
                        c.input_upper[k]
                    ),
                );
            }
        }
        None => r.warning(
            format!("input_upper[{k}]"),
            format!("the URDF states no effort limit for `{name}`, so the effort bounds cannot be checked"),
        ),
    }
}

/// The initial position of joint `k` within the URDF's position limits.
fn check_initial_position(r: &mut Report, j: &ChainJoint, k: usize, x0: &[f64]) {
    let (pu, _, _) = units(j);
    let name = &j.name;
    let p = 2 * k;
    let q = x0[p];
    let outside =
        j.limits.lower.is_some_and(|l| below(q, l)) || j.limits.upper.is_some_and(|u| above(q, u));
    if outside {
        r.error(
            format!("initial_state[{p}]"),
            format!(
                "{q} {pu} is outside `{name}`'s URDF position limits [{}, {}] {pu}",
                j.limits.lower.unwrap_or(f64::NEG_INFINITY),
                j.limits.upper.unwrap_or(f64::INFINITY)
            ),
        );
    }
}

/// The initial state against the controller's own bounds (soft ones only warn).
fn check_initial_state<S: AsRef<str>>(r: &mut Report, c: &BoundsCheck<'_, S>, x0: &[f64]) {
    for (s, &x) in x0.iter().enumerate() {
        let (lo, hi) = (c.state_lower[s], c.state_upper[s]);
        if x >= lo && x <= hi {
            continue;
        }
        if c.soft_state_indices.contains(&s) {
            r.warning(
                format!("initial_state[{s}]"),
                format!(
                    "x[{s}] = {x} is outside the soft bounds [{lo}, {hi}]: the first cycles will pay slack"
                ),
            );
        } else {
            r.error(
                format!("initial_state[{s}]"),
                format!(
                    "x[{s}] = {x} is outside the hard bounds [{lo}, {hi}] (state_lower[{s}], \
                     state_upper[{s}]): the first QP would be infeasible"
                ),
            );
        }
    }
}
