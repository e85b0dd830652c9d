//! What bounds the tracking error of the `tracking` scenario at a given controller rate: one
//! closed-loop run, then the error by definition, by time window and by component, how well
//! the plan predicts one period ahead, and how often each constraint row of the plan is
//! active (docs/benchmarks.md, "What bounds the 1 kHz position RMS").
//!
//! ```text
//! cargo run --release -p rrbot --example rate_study -- RATE [DURATION] [SKIP] [old=>new]...
//! ```
//!
//! `RATE` in Hz (default 100), `DURATION` in s (default 65), `SKIP` the seconds of start-up
//! left out of the steady-state figures (default 5); every `old=>new` replaces text in the
//! scenario's YAML, for a diagnostic variant, e.g.
//! `"input_rate_upper: [10.0, 10.0]=>input_rate_upper: [1.0e4, 1.0e4]"`. With `TRACE=FILE`
//! every cycle's time, positions, same-instant references and efforts are written as CSV.
//!
//! Printed:
//! - the position RMS as the diagnostics define it (`r₁ − x₀`: the reference one control
//!   period ahead of the state, mpc-report's RMS) and at the same instant (`r(t) − q(t)`),
//!   over the whole run and over `t ≥ SKIP`, and the share of the squared error before `SKIP`;
//! - per joint, the steady-state same-instant error fitted as `a sin + b cos` of the sine's
//!   phase: an amplitude error and a time shift, and what the fit leaves;
//! - the RMS of the plan's predicted `x₁` positions against the positions measured one period
//!   later (the model, stage 0's resampling to `T` and the plant's hold of the command);
//! - the share of cycles whose plan has the first move's rate row, the second's, a later one,
//!   or an effort bound active, and the time the first move's row was last active.

use mpc_sim::reference::SineReference;
use mpc_sim::scenario::{Origin, Overrides, Scenario};
use mpc_sim::sim::Simulation;
use rrbot::preset::BUILTIN;
use rrbot::scenario::from_yaml_str;

/// Which rows of each cycle's plan were active, counted over the run.
#[derive(Debug, Default)]
struct Activity {
    cycles: u64,
    first_rate: u64,
    second_rate: u64,
    later_rate: u64,
    effort_bound: u64,
    last_first_rate: Option<f64>,
    prediction_sq: f64,
    predictions: usize,
}

/// The scenario `tracking` with the command line's edits, rate and duration.
fn scenario(args: &[String]) -> (Scenario, f64) {
    let rate: f64 = args.first().map_or(100.0, |s| s.parse().expect("RATE"));
    let duration: f64 = args.get(1).map_or(65.0, |s| s.parse().expect("DURATION"));
    let skip: f64 = args.get(2).map_or(5.0, |s| s.parse().expect("SKIP"));
    let mut yaml = BUILTIN
        .iter()
        .find(|(n, _)| *n == "tracking")
        .expect("the tracking scenario")
        .1
        .to_string();
    for edit in args.iter().skip(3) {
        let (old, new) = edit.split_once("=>").expect("an edit is old=>new");
        assert!(yaml.contains(old), "`{old}` is not in the scenario");
        yaml = yaml.replace(old, new);
    }
    let over = Overrides {
        rate: Some(rate),
        duration: Some(duration),
        ..Default::default()
    };
    let s = from_yaml_str("study", Origin::Builtin("study".into()), &yaml, &over);
    (s.expect("the edited scenario"), skip)
}

/// `|du|` at its bound `[lo, hi]` (within 1e-6 relative).
fn at_bound(du: f64, lo: f64, hi: f64) -> bool {
    du >= hi * (1.0 - 1e-6) || du <= lo * (1.0 - 1e-6)
}

/// Runs every cycle, recording which rows of the plan are active and the one-period
/// prediction error.
fn run(sim: &mut Simulation) -> Activity {
    let spec = sim.scenario().config.spec.clone();
    let (nu, n) = (spec.input_upper.len(), spec.horizon);
    let period = sim.scenario().period_ns() as f64 * 1e-9;
    let sigma = period / sim.scenario().config.dt;
    let tau1 = 0.5 * (1.0 + sigma);
    let mut prev = vec![0.0; nu];
    let mut predicted = vec![0.0; 2 * nu];
    let mut a = Activity::default();
    while !sim.finished() {
        sim.step().expect("a cycle");
        let t = (sim.log().len() - 1) as f64 * period;
        let (q, _, _) = sim.log().joint_state(sim.log().len() - 1);
        if a.cycles > 0 {
            for j in 0..nu {
                a.prediction_sq += (predicted[2 * j] - q[j]).powi(2);
                a.predictions += 1;
            }
        }
        let c = sim.manager().controller();
        let solver = c.solver().expect("a configured solver");
        let u = solver.inputs();
        predicted.copy_from_slice(&solver.predicted_states()[..2 * nu]);
        let (mut f, mut s, mut l, mut b) = (false, false, false, false);
        for j in 0..nu {
            let (lo, hi) = (spec.delta_lower[j], spec.delta_upper[j]);
            f |= at_bound(u[j] - prev[j], sigma * lo, sigma * hi);
            s |= at_bound(u[nu + j] - u[j], tau1 * lo, tau1 * hi);
            l |= (2..n).any(|k| at_bound(u[k * nu + j] - u[(k - 1) * nu + j], lo, hi));
            b |= (0..n).any(|k| {
                let v = u[k * nu + j];
                at_bound(v, spec.input_lower[j], spec.input_upper[j])
            });
        }
        if f {
            a.last_first_rate = Some(t);
        }
        a.cycles += 1;
        a.first_rate += f as u64;
        a.second_rate += s as u64;
        a.later_rate += l as u64;
        a.effort_bound += b as u64;
        prev.copy_from_slice(c.last_command().expect("a command"));
    }
    a
}

/// Error sums of one run: diagnostics and same-instant, whole run and steady state, and per
/// joint the normal equations of the fit `e ≈ a sin + b cos` over the steady state.
#[derive(Debug, Default)]
struct Errors {
    diag: [f64; 2],
    same: [f64; 2],
    count: [usize; 2],
    /// Σ e·sin, Σ e·cos, Σ sin², Σ cos², Σ sin·cos, Σ e², samples.
    fit: Vec<[f64; 7]>,
}

fn errors(sim: &Simulation, skip: f64) -> Errors {
    let log = sim.log();
    let nu = log.joint_state(0).0.len();
    let settings = &sim.scenario().sim.reference;
    let reference = SineReference::new(settings.clone(), 0.01, 1);
    let w = std::f64::consts::TAU * settings.frequency;
    let mut r = vec![0.0; 2 * nu];
    let mut e = Errors {
        fit: vec![[0.0; 7]; nu],
        ..Default::default()
    };
    for k in 0..log.len() {
        let t = log.times_ns()[k] as f64 * 1e-9;
        reference.sample(t, &mut r);
        let r1 = &log.reference(k)[..2 * nu];
        let (q, _, _) = log.joint_state(k);
        let (sn, cs) = (w * t).sin_cos();
        for j in 0..nu {
            let (ed, es) = (r1[2 * j] - q[j], r[2 * j] - q[j]);
            for (i, on) in [true, t >= skip].into_iter().enumerate() {
                if on {
                    e.diag[i] += ed * ed;
                    e.same[i] += es * es;
                    e.count[i] += 1;
                }
            }
            if t >= skip {
                let f = &mut e.fit[j];
                for (s, v) in
                    f.iter_mut()
                        .zip([es * sn, es * cs, sn * sn, cs * cs, sn * cs, es * es, 1.0])
                {
                    *s += v;
                }
            }
        }
    }
    e
}

fn trace(sim: &Simulation, path: &str) {
    let log = sim.log();
    let reference = SineReference::new(sim.scenario().sim.reference.clone(), 0.01, 1);
    let mut r = vec![0.0; reference.nx()];
    let mut out = String::from("t,q1,q2,r1,r2,u1,u2\n");
    for k in 0..log.len() {
        let t = log.times_ns()[k] as f64 * 1e-9;
        reference.sample(t, &mut r);
        let (q, _, u) = log.joint_state(k);
        out += &format!(
            "{t},{},{},{},{},{},{}\n",
            q[0], q[1], r[0], r[2], u[0], u[1]
        );
    }
    std::fs::write(path, out).expect("writing TRACE");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (scenario, skip) = scenario(&args);
    let (rate, sigma) = (
        scenario.update_rate,
        scenario.period_ns() as f64 * 1e-9 / scenario.config.dt,
    );
    let amplitude = scenario.sim.reference.amplitude.clone();
    let w = std::f64::consts::TAU * scenario.sim.reference.frequency;
    let mut sim = Simulation::new(scenario).expect("the simulation");
    let a = run(&mut sim);
    if let Ok(path) = std::env::var("TRACE") {
        trace(&sim, &path);
    }
    let s = sim.summary();
    let e = errors(&sim, skip);
    let rms = |sq: f64, n: usize| (sq / n.max(1) as f64).sqrt();
    println!(
        "rate {rate} Hz, σ = {sigma}: {} cycles, {} optimal, {} held, largest effort rate {:.2} N·m/s",
        s.cycles, s.optimal, s.holds, s.max_effort_rate
    );
    println!(
        "position RMS, whole run: diagnostics (r₁ − x₀) {:.5}, same-instant {:.5}",
        rms(e.diag[0], e.count[0]),
        rms(e.same[0], e.count[0])
    );
    println!(
        "position RMS, t ≥ {skip} s:  diagnostics (r₁ − x₀) {:.5}, same-instant {:.5}",
        rms(e.diag[1], e.count[1]),
        rms(e.same[1], e.count[1])
    );
    println!(
        "share of the whole run's squared error before t = {skip} s: diagnostics {:.1} %, same-instant {:.1} %",
        100.0 * (1.0 - e.diag[1] / e.diag[0]),
        100.0 * (1.0 - e.same[1] / e.same[0])
    );
    for (j, f) in e.fit.iter().enumerate() {
        let det = f[2] * f[3] - f[4] * f[4];
        let (sa, sb) = (
            (f[0] * f[3] - f[1] * f[4]) / det,
            (f[1] * f[2] - f[0] * f[4]) / det,
        );
        let rest = (f[5] / f[6] - (sa * sa + sb * sb) / 2.0).max(0.0).sqrt();
        // q = r − e ≈ (A − a) sin(wt) − b cos(wt): an amplitude error and a time shift b/(A w).
        println!(
            "  joint {}, t ≥ {skip} s: r − q ≈ {sa:+.5} sin {sb:+.5} cos — q's amplitude {:+.2} % off the reference's, q lags it by {:+.1} ms; rest RMS {rest:.5}",
            j + 1,
            -100.0 * sa / amplitude[j],
            1e3 * sb / (amplitude[j] * w),
        );
    }
    println!(
        "plan's x₁ against the position measured one period later: RMS {:.2e} rad",
        rms(a.prediction_sq, a.predictions)
    );
    let pct = |x: u64| 100.0 * x as f64 / a.cycles as f64;
    println!(
        "cycles with an active row in the plan: first move's rate {:.2} % (last at {}), second move's {:.2} %, later moves' {:.2} %, an effort bound {:.2} %",
        pct(a.first_rate),
        a.last_first_rate.map_or("never".into(), |t| format!("{t:.2} s")),
        pct(a.second_rate),
        pct(a.later_rate),
        pct(a.effort_bound)
    );
}
