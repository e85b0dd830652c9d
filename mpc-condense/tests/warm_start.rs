//! The warm start of `QpMpc`: blocks shift on their own, and a failed or non-finite solve can
//! never leak into the next cycle (the original's NaN-slack cascade).

use mpc_condense::QpMpc;
use mpc_traits::error::SolverError;
use mpc_traits::model::LtiModel;
use mpc_traits::mpc::FormulationKind;
use mpc_traits::mpc::{
    MpcInput, MpcSolver, MpcSpec, SlackPenalty, TerminalCost, WarmStart, Weights,
};
use mpc_traits::qp::{QpBounds, QpProblem};
use mpc_traits::solver::{DualWarmStart, QpSolver, SolveInfo, SolverStatus};
use nalgebra::dmatrix;
use std::sync::{Arc, Mutex};

/// What the scripted backend saw.
#[derive(Default, Debug)]
struct Seen {
    warm_primal: Vec<Vec<f64>>,
    warm_rows: Vec<Vec<f64>>,
    colds: usize,
}

/// A backend that returns scripted iterates and statuses.
struct Scripted {
    n: usize,
    m: usize,
    script: Vec<(SolverStatus, Vec<f64>)>,
    z: Vec<f64>,
    yb: Vec<f64>,
    yr: Vec<f64>,
    seen: Arc<Mutex<Seen>>,
}

impl QpSolver for Scripted {
    fn backend(&self) -> &'static str {
        "scripted"
    }
    fn dimensions(&self) -> (usize, usize) {
        (self.n, self.m)
    }
    fn update_linear_term(&mut self, _q: &[f64]) -> Result<(), SolverError> {
        Ok(())
    }
    fn update_bounds(&mut self, _b: QpBounds<'_>) -> Result<(), SolverError> {
        Ok(())
    }
    fn update_hessian(&mut self, _p: &[f64]) -> Result<(), SolverError> {
        Ok(())
    }
    fn update_constraint_matrix(&mut self, _a: &[f64]) -> Result<(), SolverError> {
        Ok(())
    }
    fn warm_start(
        &mut self,
        z: &[f64],
        dual: Option<DualWarmStart<'_>>,
    ) -> Result<(), SolverError> {
        let mut s = self.seen.lock().unwrap();
        s.warm_primal.push(z.to_vec());
        s.warm_rows
            .push(dual.map(|d| d.rows.to_vec()).unwrap_or_default());
        Ok(())
    }
    fn cold_start(&mut self) {
        self.seen.lock().unwrap().colds += 1;
    }
    fn solve(&mut self) -> SolveInfo {
        let (status, z) = self.script.remove(0);
        self.z = z;
        // Row duals: step-major values 1, 2, 3, … so the shift is visible.
        for (i, y) in self.yr.iter_mut().enumerate() {
            *y = i as f64 + 1.0;
        }
        SolveInfo {
            status,
            ..Default::default()
        }
    }
    fn primal(&self) -> &[f64] {
        &self.z
    }
    fn dual_bounds(&self) -> &[f64] {
        &self.yb
    }
    fn dual_rows(&self) -> &[f64] {
        &self.yr
    }
    fn allocates_in_solve(&self) -> bool {
        false
    }
}

fn spec() -> MpcSpec {
    MpcSpec {
        horizon: 3,
        weights: Weights {
            q: vec![1.0, 1.0],
            r: vec![1.0],
            s: vec![0.0],
        },
        terminal: TerminalCost::None,
        state_lower: vec![-1.0, -1.0],
        state_upper: vec![1.0, 1.0],
        soft_indices: vec![1],
        slack: SlackPenalty {
            rho1: 10.0,
            rho2: 1.0,
        },
        input_lower: vec![-1.0],
        input_upper: vec![1.0],
        delta_lower: vec![f64::NEG_INFINITY],
        delta_upper: vec![f64::INFINITY],
        general: Default::default(),
    }
}

fn build(script: Vec<(SolverStatus, Vec<f64>)>) -> (QpMpc, Arc<Mutex<Seen>>) {
    let model = LtiModel::linear(dmatrix![1.0, 0.1; 0.0, 1.0], dmatrix![0.0; 0.1]).unwrap();
    let seen = Arc::new(Mutex::new(Seen::default()));
    let s2 = Arc::clone(&seen);
    let mpc = QpMpc::new(
        Arc::new(model),
        &spec(),
        FormulationKind::Condensed,
        move |qp: &QpProblem| {
            Ok(Box::new(Scripted {
                n: qp.n(),
                m: qp.m(),
                script,
                z: vec![0.0; qp.n()],
                yb: vec![0.0; qp.n()],
                yr: vec![0.0; qp.m()],
                seen: s2,
            }) as Box<dyn QpSolver>)
        },
    )
    .unwrap();
    (mpc, seen)
}

fn input() -> MpcInput<'static> {
    MpcInput {
        x0: &[0.1, 0.0],
        reference: &[0.0, 0.0],
        u_prev: &[0.0],
        first_step_scale: 1.0,
        input_reference: &[],
    }
}

#[test]
fn each_block_is_shifted_on_its_own() {
    // z = [u0 u1 u2 | e0 e1 e2]
    let ok = vec![0.1, 0.2, 0.3, 1.0, 2.0, 3.0];
    let (mut mpc, seen) = build(vec![
        (SolverStatus::Solved, ok.clone()),
        (SolverStatus::Solved, ok),
    ]);
    assert_eq!(mpc.solve(&input()).unwrap().warm_start, WarmStart::Cold);
    assert_eq!(mpc.solve(&input()).unwrap().warm_start, WarmStart::Shifted);
    let s = seen.lock().unwrap();
    assert_eq!(s.warm_primal[0], vec![0.2, 0.3, 0.3, 2.0, 3.0, 3.0]);
    // Rows: per step one hard position row and two soft velocity rows (3 per step).
    assert_eq!(
        s.warm_rows[0],
        vec![4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 7.0, 8.0, 9.0]
    );
}

#[test]
fn the_shift_follows_the_time_the_plan_has_aged() {
    // z = [u0 u1 u2 | e0 e1 e2]; one solve, then warm starts at three control periods.
    let ok = vec![0.1, 0.2, 0.3, 1.0, 2.0, 3.0];
    let (mut mpc, seen) = build(vec![(SolverStatus::Solved, ok.clone()); 4]);
    mpc.solve(&input()).unwrap();
    for scale in [0.1, 2.0, 0.6] {
        let out = mpc
            .solve(&MpcInput {
                first_step_scale: scale,
                ..input()
            })
            .unwrap();
        assert_eq!(out.warm_start, WarmStart::Shifted);
    }
    let s = seen.lock().unwrap();
    // 1 kHz with dt = 10 ms: the plan is a tenth of a step old, so it is kept in place
    // (shifting it a whole step each 1 ms cycle would run it ahead of time).
    assert_eq!(s.warm_primal[0], ok);
    // T = 2·dt: two steps.
    assert_eq!(s.warm_primal[1], vec![0.3, 0.3, 0.3, 3.0, 3.0, 3.0]);
    // σ = 0.6 rounds to one step.
    assert_eq!(s.warm_primal[2], vec![0.2, 0.3, 0.3, 2.0, 3.0, 3.0]);
}

#[test]
fn a_nan_slack_cannot_leak_into_the_next_cycle() {
    let bad = vec![0.1, 0.2, 0.3, 1.0, f64::NAN, 3.0];
    let ok = vec![0.1, 0.2, 0.3, 0.0, 0.0, 0.0];
    let (mut mpc, seen) = build(vec![
        (SolverStatus::Solved, ok.clone()),
        (SolverStatus::Solved, bad),
        (SolverStatus::Solved, ok.clone()),
        (SolverStatus::Solved, ok),
    ]);
    mpc.solve(&input()).unwrap();
    // The backend claims success with a NaN slack: reported as a numerical error.
    let out = mpc.solve(&input()).unwrap();
    assert_eq!(out.info.status, SolverStatus::NumericalError);
    assert!(out.cost.is_nan());
    // Next cycle: cold, and says why; the plan is the previous finite one, never NaN.
    let out = mpc.solve(&input()).unwrap();
    assert_eq!(out.warm_start, WarmStart::ColdAfterFailure);
    assert!(mpc.slacks().iter().all(|v| v.is_finite()));
    // And the one after is warm again, from finite values only.
    assert_eq!(mpc.solve(&input()).unwrap().warm_start, WarmStart::Shifted);
    let s = seen.lock().unwrap();
    assert!(s.warm_primal.iter().flatten().all(|v| v.is_finite()));
    assert_eq!(s.warm_primal.len(), 2);
}

#[test]
fn an_infeasible_solve_forces_a_cold_start() {
    let ok = vec![0.1, 0.2, 0.3, 0.0, 0.0, 0.0];
    let (mut mpc, seen) = build(vec![
        (SolverStatus::Solved, ok.clone()),
        (SolverStatus::PrimalInfeasible, ok.clone()),
        (SolverStatus::Solved, ok),
    ]);
    mpc.solve(&input()).unwrap();
    mpc.solve(&input()).unwrap();
    assert_eq!(
        mpc.solve(&input()).unwrap().warm_start,
        WarmStart::ColdAfterFailure
    );
    assert_eq!(seen.lock().unwrap().colds, 2);
}

#[test]
fn bad_input_is_an_error_not_a_solve() {
    let (mut mpc, _) = build(vec![]);
    let e = mpc.solve(&MpcInput {
        x0: &[f64::NAN, 0.0],
        ..input()
    });
    assert!(matches!(e, Err(SolverError::InvalidData(_))));
    let e = mpc.solve(&MpcInput {
        reference: &[0.0; 3],
        ..input()
    });
    assert!(matches!(e, Err(SolverError::Dimension { .. })));
    for scale in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let e = mpc.solve(&MpcInput {
            first_step_scale: scale,
            ..input()
        });
        assert!(
            matches!(&e, Err(SolverError::InvalidData(m)) if m.contains("first_step_scale")),
            "{scale}: {e:?}"
        );
    }
}

/// A backend whose sizes are not the QP's is refused, naming what differs.
#[test]
fn a_backend_of_other_sizes_is_refused_naming_them() {
    let model = LtiModel::linear(dmatrix![1.0, 0.1; 0.0, 1.0], dmatrix![0.0; 0.1]).unwrap();
    let build = |dn: usize, dm: usize| {
        let backend = move |qp: &QpProblem| {
            Ok(Box::new(Scripted {
                n: qp.n() + dn,
                m: qp.m() + dm,
                script: vec![],
                z: vec![],
                yb: vec![],
                yr: vec![],
                seen: Default::default(),
            }) as Box<dyn QpSolver>)
        };
        let model = Arc::new(model.clone());
        match QpMpc::new(model, &spec(), FormulationKind::Condensed, backend) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("a backend of other sizes was accepted"),
        }
    };
    let rows = build(0, 1);
    assert!(rows.contains("backend rows"), "{rows}");
    let variables = build(1, 0);
    assert!(variables.contains("backend variables"), "{variables}");
}
