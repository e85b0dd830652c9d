//! `mpc-sim model` / `rrbot model`: the robot description's dynamics and linearisation at
//! one operating point, as JSON — for checking a robot (any serial arm's URDF, a chain of a
//! tree through `--tip-link`; the RRBot by default in `rrbot`) before handing its model to
//! the controller.

use clap::Args;
use model_urdf::{Chain, ChainOptions, DerivativeMethod, RigidBodyModel};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// URDF file to read (a serial chain of revolute/continuous/prismatic joints, mimic
    /// joints allowed). Default (rrbot only): the RRBot description built into the binary.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// Control the chain from the root link to this link; every other branch of the tree is
    /// folded in as a fixed body (e.g. `arm_left_7_link` of a humanoid).
    #[arg(long, value_name = "LINK")]
    pub tip_link: Option<String>,
    /// Joint positions of the operating point, comma-separated, one per moving joint in chain
    /// order (rad or m). Default: all zero (the RRBot upright).
    #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Joint velocities of the operating point, comma-separated (rad/s or m/s). Default: zero.
    #[arg(long, value_name = "QD1,QD2,...", allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Joint efforts of the operating point, comma-separated (N m or N). Default: the static
    /// hold u = g(q), the efforts that keep the robot still at q.
    #[arg(long, value_name = "U1,U2,...", allow_hyphen_values = true)]
    pub u: Option<String>,
    /// Sampling time of the zero-order-hold discretisation, in seconds.
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 0.01,
        allow_negative_numbers = true
    )]
    pub dt: f64,
    /// Compute the Jacobians by central finite differences instead of analytically.
    #[arg(long)]
    pub finite_differences: bool,
}

/// A complex eigenvalue.
#[derive(Debug, Serialize)]
pub struct Eigenvalue {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

/// What `model` prints. Matrices are lists of rows; the state is interleaved
/// `[q1, qd1, q2, qd2, ...]`.
#[derive(Debug, Serialize)]
pub struct ModelReport {
    /// The robot name from the URDF.
    pub robot: String,
    /// The moving joints, root first (the order of q, qd, u).
    pub joints: Vec<String>,
    /// The mimic joints, each as `name = k · leader + offset`.
    pub mimics: Vec<String>,
    /// URDF effort limit per joint (`null`: none stated).
    pub effort_limits: Vec<Option<f64>>,
    /// Upper bound on the damping rate λ_max(M⁻¹D) at q (1/s): explicit RK4 needs steps
    /// below ≈ 2.79/λ, so the simulated plant substeps where it is large.
    pub damping_rate_bound: f64,
    /// The state names, interleaved.
    pub state: Vec<String>,
    /// Operating point: positions.
    pub q: Vec<f64>,
    /// Operating point: velocities.
    pub qd: Vec<f64>,
    /// Operating point: efforts.
    pub u: Vec<f64>,
    /// True if `u` was the static hold g(q).
    pub u_is_static_hold: bool,
    /// Gravity vector used (m/s², root frame).
    pub gravity: [f64; 3],
    /// How A_c and B_c were computed.
    pub derivatives: &'static str,
    /// Mass matrix M(q).
    #[serde(rename = "M")]
    pub mass_matrix: Vec<Vec<f64>>,
    /// Gravity torques g(q).
    #[serde(rename = "g")]
    pub gravity_torques: Vec<f64>,
    /// Continuous-time A_c = ∂f/∂x.
    #[serde(rename = "A_c")]
    pub a_c: Vec<Vec<f64>>,
    /// Continuous-time B_c = ∂f/∂u.
    #[serde(rename = "B_c")]
    pub b_c: Vec<Vec<f64>>,
    /// Drift f(x0, u0) (zero at an equilibrium).
    pub f0: Vec<f64>,
    /// Sampling time (s).
    pub dt: f64,
    /// Discrete A_d = exp(A_c dt).
    #[serde(rename = "A_d")]
    pub a_d: Vec<Vec<f64>>,
    /// Discrete B_d.
    #[serde(rename = "B_d")]
    pub b_d: Vec<Vec<f64>>,
    /// Discrete affine term c_d (absolute coordinates: x+ = A_d x + B_d u + c_d).
    pub c_d: Vec<f64>,
    /// Eigenvalues of A_c (unstable if any real part > 0).
    #[serde(rename = "eigenvalues_A_c")]
    pub eigenvalues_a_c: Vec<Eigenvalue>,
    /// Eigenvalues of A_d (unstable if any modulus > 1).
    #[serde(rename = "eigenvalues_A_d")]
    pub eigenvalues_a_d: Vec<Eigenvalue>,
}

/// Why `model` could not answer.
#[derive(Debug, thiserror::Error)]
pub enum ModelCmdError {
    /// A list argument is malformed or has the wrong length.
    #[error("--{arg}: {message}")]
    Argument {
        /// The option name.
        arg: &'static str,
        /// What is wrong and what is expected.
        message: String,
    },
    /// The URDF could not be read or modelled.
    #[error(transparent)]
    Urdf(#[from] model_urdf::UrdfError),
    /// Dynamics at the operating point failed.
    #[error(transparent)]
    Dynamics(#[from] model_urdf::DynamicsError),
    /// Linearisation or discretisation failed.
    #[error(transparent)]
    Linearize(#[from] model_urdf::LinearizeError),
    /// Eigenvalues did not converge.
    #[error("the eigenvalues of {0} did not converge")]
    Eigenvalues(&'static str),
}

/// Parses a comma-separated list of `n` finite numbers.
fn parse_list(
    arg: &'static str,
    text: &str,
    n: usize,
    joints: &[String],
) -> Result<Vec<f64>, ModelCmdError> {
    let bad = |message: String| ModelCmdError::Argument { arg, message };
    let values = text
        .split(',')
        .map(str::trim)
        .enumerate()
        .map(|(i, s)| match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(bad(format!(
                "value {} is {v}; every value must be finite",
                i + 1
            ))),
            Err(_) => Err(bad(format!("value {} (`{s}`) is not a number", i + 1))),
        })
        .collect::<Result<Vec<f64>, _>>()?;
    if values.len() != n {
        return Err(bad(format!(
            "expected {n} comma-separated values (one per joint: {}), got {}",
            joints.join(", "),
            values.len()
        )));
    }
    Ok(values)
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn eigenvalues(name: &'static str, m: &DMatrix<f64>) -> Result<Vec<Eigenvalue>, ModelCmdError> {
    let schur = nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, 10_000)
        .ok_or(ModelCmdError::Eigenvalues(name))?;
    let mut e: Vec<Eigenvalue> = schur
        .complex_eigenvalues()
        .iter()
        .map(|c| Eigenvalue { re: c.re, im: c.im })
        .collect();
    // Largest real part first: the one that decides stability.
    e.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    Ok(e)
}

/// The robot model from `--urdf`, or from `builtin_urdf` when none is given.
fn load_model(args: &ModelArgs, builtin_urdf: &str) -> Result<RigidBodyModel, ModelCmdError> {
    let options = ChainOptions {
        tip_link: args.tip_link.clone(),
        ..ChainOptions::default()
    };
    Ok(RigidBodyModel::new(match &args.urdf {
        Some(path) => Chain::from_urdf_file_with(path, &options)?,
        None => Chain::from_urdf_str_with(builtin_urdf, &options)?,
    }))
}

/// Where the model is linearized.
struct OperatingPoint {
    q: Vec<f64>,
    qd: Vec<f64>,
    u: Vec<f64>,
    /// `u` was not given: it is the torque that holds `q` still against gravity.
    u_is_static_hold: bool,
}

/// The operating point from the arguments: `q` and `qd` default to zero, `u` to the torque
/// that holds `q` still against gravity.
fn operating_point(
    args: &ModelArgs,
    model: &RigidBodyModel,
    joints: &[String],
) -> Result<OperatingPoint, ModelCmdError> {
    let n = model.dof();
    let list = |arg, text: &Option<String>| match text {
        Some(t) => parse_list(arg, t, n, joints),
        None => Ok(vec![0.0; n]),
    };
    let q = list("q", &args.q)?;
    let qd = list("qd", &args.qd)?;
    let (u, u_is_static_hold) = match &args.u {
        Some(t) => (parse_list("u", t, n, joints)?, false),
        None => (model.static_hold(&q)?.as_slice().to_vec(), true),
    };
    Ok(OperatingPoint {
        q,
        qd,
        u,
        u_is_static_hold,
    })
}

/// One line per mimic joint: `joint = multiplier · leader + offset`.
fn mimic_descriptions(chain: &Chain) -> Vec<String> {
    chain
        .mimics
        .iter()
        .map(|m| {
            let leader = &chain.joints[m.leader].name;
            format!(
                "{} = {} · {leader} + {}",
                m.joint.name, m.multiplier, m.offset
            )
        })
        .collect()
}

/// Builds the report for `args`, with `builtin_urdf` as the default description (read when
/// `args.urdf` is `None`). Refuses, naming the option, a `--dt` that is not finite and
/// positive and a `--q`, `--qd` or `--u` that is not one finite number per joint
/// ([`ModelCmdError::Argument`]); then what reading the URDF, the dynamics, the
/// linearisation and discretisation refuse, and eigenvalues that do not converge. Allocates;
/// dense `O(n³)` linear algebra (mass matrix, matrix exponential, two eigenvalue
/// decompositions) for `n` joints.
pub fn run(args: &ModelArgs, builtin_urdf: &str) -> Result<ModelReport, ModelCmdError> {
    if !(args.dt > 0.0 && args.dt.is_finite()) {
        return Err(ModelCmdError::Argument {
            arg: "dt",
            message: format!("must be a finite number of seconds > 0, got {}", args.dt),
        });
    }
    let model = load_model(args, builtin_urdf)?;
    let n = model.dof();
    let joints: Vec<String> = model
        .chain()
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();
    let OperatingPoint {
        q,
        qd,
        u,
        u_is_static_hold,
    } = operating_point(args, &model, &joints)?;
    let method = if args.finite_differences {
        DerivativeMethod::central_difference()
    } else {
        DerivativeMethod::Analytic
    };
    let lin = model.linearize(&q, &qd, &u, method)?;
    let discrete = lin.discretize(args.dt)?;
    let vec = |v: &DVector<f64>| v.as_slice().to_vec();
    let chain = model.chain();
    let mut minv = DMatrix::zeros(n, n);
    let damping_rate_bound = model.damping_rate_bound(&mut model.workspace(), &q, &mut minv)?;
    Ok(ModelReport {
        robot: chain.robot_name.clone(),
        mimics: mimic_descriptions(chain),
        effort_limits: chain.joints.iter().map(|j| j.limits.effort).collect(),
        damping_rate_bound,
        state: joints
            .iter()
            .flat_map(|j| [format!("{j}/position"), format!("{j}/velocity")])
            .collect(),
        joints,
        q,
        qd,
        u,
        u_is_static_hold,
        gravity: model.gravity(),
        derivatives: if args.finite_differences {
            "central finite differences"
        } else {
            "analytic (tangent RNEA)"
        },
        mass_matrix: rows(&lin.mass_matrix),
        gravity_torques: vec(&lin.gravity),
        a_c: rows(&lin.a),
        b_c: rows(&lin.b),
        f0: vec(&lin.f0),
        dt: args.dt,
        a_d: rows(&discrete.a),
        b_d: rows(&discrete.b),
        c_d: vec(&discrete.c),
        eigenvalues_a_c: eigenvalues("A_c", &lin.a)?,
        eigenvalues_a_d: eigenvalues("A_d", &discrete.a)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(q: Option<&str>, u: Option<&str>) -> ModelArgs {
        ModelArgs {
            urdf: None,
            tip_link: None,
            q: q.map(String::from),
            qd: None,
            u: u.map(String::from),
            dt: 0.01,
            finite_differences: false,
        }
    }

    #[test]
    fn upright_rrbot_is_an_unstable_equilibrium() {
        let r = run(&args(None, None), crate::RRBOT_URDF_FOR_TESTS).unwrap();
        assert_eq!(r.joints, ["joint1", "joint2"]);
        assert!(r.u_is_static_hold);
        assert!(r.f0.iter().all(|f| f.abs() < 1e-15));
        assert!(r.eigenvalues_a_c[0].re > 0.0);
        let top = &r.eigenvalues_a_d[0];
        assert!((top.re * top.re + top.im * top.im).sqrt() > 1.0);
    }

    #[test]
    fn horizontal_arm_hold_is_17_7_newton_metres() {
        let r = run(
            &args(Some("1.5707963267948966, 0"), None),
            crate::RRBOT_URDF_FOR_TESTS,
        )
        .unwrap();
        assert!((r.u[0] + 17.658).abs() < 1e-9);
    }

    #[test]
    fn bad_lists_are_errors_naming_the_option() {
        for (q, u, needle) in [
            (Some("0.1"), None, "--q: expected 2 comma-separated values"),
            (
                Some("0.1,abc"),
                None,
                "--q: value 2 (`abc`) is not a number",
            ),
            (Some("0.1,NaN"), None, "--q: value 2 is NaN"),
            (None, Some("1,2,3"), "--u: expected 2"),
        ] {
            let e = run(&args(q, u), crate::RRBOT_URDF_FOR_TESTS)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(needle), "{e}");
        }
        let mut a = args(None, None);
        a.dt = 0.0;
        assert!(run(&a, crate::RRBOT_URDF_FOR_TESTS)
            .unwrap_err()
            .to_string()
            .starts_with("--dt"));
        a.dt = 0.01;
        a.urdf = Some("/no/such/robot.urdf".into());
        let e = run(&a, crate::RRBOT_URDF_FOR_TESTS)
            .unwrap_err()
            .to_string();
        assert!(e.contains("/no/such/robot.urdf"), "{e}");
    }
}
