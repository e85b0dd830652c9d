//! Shared test fixtures: a deterministic mock `MpcSolver` that can be told to fail, and
//! configurations.
#![allow(dead_code)]

use mpc_config::config::MpcConfig;
use mpc_controller::{LoanedInterfaces, MpcController};
use mpc_traits::model::ModelBase;
use mpc_traits::mpc::{
    MpcDims, MpcInput, MpcOutcome, MpcSolver, MpcSpec, WarmStart, WeightTuner, WeightUpdate,
    Weights,
};
use mpc_traits::solver::{SolveInfo, SolverStatus};
use mpc_traits::{ConfigError, SolverError};
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// A 2-joint arm, nx = 4, nu = 2, the RRBot's sizes and limits, horizon 10 (the benchmark
/// `benches/update_cycle.rs` reads the same file).
pub const RRBOT_YAML: &str = include_str!("rrbot.yaml");

/// How the mock answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Mode {
    /// Optimal, u = weight-dependent proportional law, clipped to the limits.
    Normal = 0,
    /// Max iterations with residuals far above the thresholds: a failure.
    Fail = 1,
    /// Max iterations with tiny residuals: approximate.
    Approximate = 2,
    /// "Solved" but with a NaN input.
    NanSolution = 3,
    /// Primal infeasible.
    Infeasible = 4,
    /// "Solved" with an input far outside the limits.
    OutOfLimits = 5,
}

/// Tells a mock (from the test thread) how to answer.
#[derive(Debug, Default)]
pub struct MockControl {
    mode: AtomicU8,
    reference_len: AtomicUsize,
}

impl MockControl {
    pub fn set(&self, m: Mode) {
        self.mode.store(m as u8, Ordering::SeqCst);
    }
    /// Length of the reference slice the last solve received.
    pub fn reference_len(&self) -> usize {
        self.reference_len.load(Ordering::SeqCst)
    }
    fn get(&self) -> Mode {
        match self.mode.load(Ordering::SeqCst) {
            1 => Mode::Fail,
            2 => Mode::Approximate,
            3 => Mode::NanSolution,
            4 => Mode::Infeasible,
            5 => Mode::OutOfLimits,
            _ => Mode::Normal,
        }
    }
}

/// Deterministic stand-in for a formulation + backend. Input j of the plan:
/// `u_k[j] = 0.5^k · clip(−Σᵢ qᵢ eᵢ / (Σᵢ qᵢ + r_j + s_j))`, `e = x₀ − r₁`, clipped to the
/// input and rate limits. Larger `R` → smaller `|u|`, as a real MPC. Never allocates in
/// `solve` / `apply_weights`.
pub struct MockSolver {
    dims: MpcDims,
    weights: Weights,
    spec: MpcSpec,
    inputs: Vec<f64>,
    slacks: Vec<f64>,
    states: Vec<f64>,
    control: Arc<MockControl>,
    warm: bool,
}

impl MockSolver {
    pub fn new(config: &MpcConfig, control: Arc<MockControl>) -> Self {
        let dims = config.spec.dims(config.nx(), config.nu());
        Self {
            dims,
            weights: config.spec.weights.clone(),
            spec: config.spec.clone(),
            inputs: vec![0.0; dims.nu * dims.horizon],
            slacks: vec![0.0; dims.n_soft * dims.horizon],
            states: vec![0.0; dims.nx * dims.horizon],
            control,
            warm: false,
        }
    }
}

fn info(status: SolverStatus, residual: f64) -> SolveInfo {
    SolveInfo {
        status,
        native_status: status as i64,
        iterations: 7,
        objective: 1.0,
        primal_residual: residual,
        dual_residual: residual,
        setup_time: Duration::from_micros(3),
        solve_time: Duration::from_micros(11),
    }
}

impl MpcSolver for MockSolver {
    fn dims(&self) -> MpcDims {
        self.dims
    }

    fn solve(&mut self, input: &MpcInput<'_>) -> Result<MpcOutcome, SolverError> {
        input.validate(self.dims)?;
        self.control
            .reference_len
            .store(input.reference.len(), Ordering::SeqCst);
        let MpcDims {
            nx, nu, horizon, ..
        } = self.dims;
        let qsum: f64 = self.weights.q.iter().sum();
        let mut qe = 0.0;
        for i in 0..nx {
            qe += self.weights.q[i] * (input.x0[i] - input.reference[i]);
        }
        for j in 0..nu {
            let raw = -qe / (qsum + self.weights.r[j] + self.weights.s[j]);
            let (dlo, dhi) = self.spec.rate_interval(j, 0, input.first_step_scale);
            let lo = self.spec.input_lower[j].max(input.u_prev[j] + dlo);
            let hi = self.spec.input_upper[j].min(input.u_prev[j] + dhi);
            let u0 = raw.clamp(lo, hi);
            for k in 0..horizon {
                self.inputs[k * nu + j] = u0 * 0.5f64.powi(k as i32);
            }
        }
        for (k, s) in self.slacks.iter_mut().enumerate() {
            *s = if k == 0 { 0.25 } else { 0.0 };
        }
        let mode = self.control.get();
        let (status, residual) = match mode {
            Mode::Normal => (SolverStatus::Solved, 1e-9),
            Mode::Fail => (SolverStatus::MaxIterations, 1.0),
            Mode::Approximate => (SolverStatus::MaxIterations, 1e-6),
            Mode::NanSolution => {
                self.inputs[0] = f64::NAN;
                (SolverStatus::Solved, 1e-9)
            }
            Mode::Infeasible => (SolverStatus::PrimalInfeasible, f64::NAN),
            Mode::OutOfLimits => {
                self.inputs[0] = 1e3;
                (SolverStatus::Solved, 1e-9)
            }
        };
        let warm_start = if self.warm {
            WarmStart::Shifted
        } else {
            WarmStart::Cold
        };
        self.warm = status.is_optimal();
        Ok(MpcOutcome {
            info: info(status, residual),
            warm_start,
            cost: if status.is_infeasible() {
                f64::NAN
            } else {
                2.5
            },
            refresh_time: Duration::from_micros(2),
        })
    }

    fn inputs(&self) -> &[f64] {
        &self.inputs
    }
    fn slacks(&self) -> &[f64] {
        &self.slacks
    }
    fn predicted_states(&self) -> &[f64] {
        &self.states
    }
    fn reset(&mut self) {
        self.warm = false;
    }
    fn weights(&self) -> &Weights {
        &self.weights
    }
    fn tuner(&self) -> Box<dyn WeightTuner> {
        Box::new(MockTuner {
            nx: self.dims.nx,
            nu: self.dims.nu,
        })
    }
    fn apply_weights(&mut self, update: &WeightUpdate) -> Result<(), SolverError> {
        let w = &update.weights;
        if w.q.len() != self.dims.nx || w.r.len() != self.dims.nu || w.s.len() != self.dims.nu {
            return Err(SolverError::Dimension {
                what: "weights",
                expected: self.dims.nx,
                got: w.q.len(),
            });
        }
        self.weights.q.copy_from_slice(&w.q);
        self.weights.r.copy_from_slice(&w.r);
        self.weights.s.copy_from_slice(&w.s);
        Ok(())
    }
    fn backend(&self) -> &'static str {
        "mock"
    }
    fn allocates_in_solve(&self) -> bool {
        false
    }
}

struct MockTuner {
    nx: usize,
    nu: usize,
}

impl WeightTuner for MockTuner {
    fn new_update(&self) -> WeightUpdate {
        WeightUpdate {
            weights: Weights {
                q: vec![0.0; self.nx],
                r: vec![0.0; self.nu],
                s: vec![0.0; self.nu],
            },
            data: vec![0.0; self.nu],
        }
    }
    fn prepare(&mut self, w: &Weights, out: &mut WeightUpdate) -> Result<(), ConfigError> {
        w.validate(self.nx, self.nu)?;
        out.weights.q.clone_from(&w.q);
        out.weights.r.clone_from(&w.r);
        out.weights.s.clone_from(&w.s);
        let qsum: f64 = w.q.iter().sum();
        for j in 0..self.nu {
            out.data[j] = 1.0 / (qsum + w.r[j] + w.s[j]);
        }
        Ok(())
    }
}

/// A controller initialised with `yaml`, the mock solver installed; returns its control.
pub fn mock_controller(yaml: &str) -> (MpcController, Arc<MockControl>) {
    let control = Arc::new(MockControl::default());
    let c2 = control.clone();
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(yaml, None).unwrap();
    c.set_solver_builder(Box::new(
        move |_m: Arc<dyn ModelBase>,
              cfg: &MpcConfig|
              -> Result<Box<dyn MpcSolver>, mpc_controller::ControllerError> {
            Ok(Box::new(MockSolver::new(cfg, c2.clone())))
        },
    ))
    .unwrap();
    (c, control)
}

/// Runs one cycle with `state` (writing `command`), as ros2_control's `update` returns it.
pub fn step(
    c: &mut MpcController,
    state: &[f64],
    command: &mut [f64],
) -> mpc_controller::ReturnType {
    c.update(
        Duration::ZERO,
        Duration::from_millis(10),
        LoanedInterfaces { state, command },
    )
}

/// [`step`] with the typed result (`try_update`).
#[allow(dead_code)] // not every test binary that includes `common` uses it
pub fn try_step(
    c: &mut MpcController,
    state: &[f64],
    command: &mut [f64],
) -> Result<mpc_controller::CycleReport, mpc_controller::UpdateError> {
    c.try_update(
        Duration::ZERO,
        Duration::from_millis(10),
        LoanedInterfaces { state, command },
    )
}
