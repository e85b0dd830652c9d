//! What [`RiccatiMpc::new`](crate::RiccatiMpc::new) will allocate and compute, from the sizes
//! alone, so that configure can refuse a horizon that would not fit before allocating it
//! (mpc-controller's `max_solver_memory_mb`), as it does for the QP formulations.
//!
//! With `N` the horizon, `n = nx + nu` the augmented state, `m` the constraint rows of all
//! stages and `c = min(m, N·(nu + n_s) + n_st)` the working set's capacity (no more
//! independent rows than primal variables; `n_s` soft states, `n_st` soft terminal rows), in
//! `f64`s:
//!
//! | part | memory | setup flops | cycle flops |
//! |------|--------|-------------|-------------|
//! | Riccati factor: `P_k`, gains, stage matrices | `N·(3n² + nx² + 2nx·nu + nu²) + O(N·n)` | `N·(2n³ + 4nu·n²)` | |
//! | rows: bounds, norms, positions, the shifted working set | `≈ 8m` | `m · N·n²` (the norms `‖a‖_{H⁻¹}`) | `m` (one scan) |
//! | working-set `LDLᵀ` and its vectors | `c² + 13c` | | `N·4n²` (one solve per iteration) |
//! | the members' half-solved gradients (`w_k = L_k⁻¹ g_k` of each row's backward sweep, the Gram matrix's factors) | `(c + 1)·N·nu + 2c` | | `s·2n²` per entering row of stage `s` (its backward sweep) |
//! | general terms: the output cost's blocks `W_k` on `x̃_k` and per-stage maps, the full rate weight, `G_k`/`H_k`/`G_N` (the solver's copy of the spec, per stage at most, and the row-major copy of `G_k`/`H_k` the rows read) | `N·(n² + nx² + nx·nu + nu² + n·r + r²) + N·nu² + 2N·nc·n + nt·nx` | `N·n²` | `N·n·r` (linear terms) `+ m_g·n` (the scan of the general rows) |
//!
//! (`r` the reference values per stage, `nc` general rows per stage, `nt` terminal rows,
//! `m_g` the QP rows they make — a soft row is two; without general terms that row is zero.)
//!
//! A time-varying solver holds the Riccati part and the general terms' blocks twice (the second
//! copy factors stages offered ahead of the next model: `MpcSolver::offer_stages`).
//!
//! The `LDLᵀ` and the members' gradients are the parts of the memory quadratic in `N` (`8c²`
//! and `8c·N·nu` bytes, `c` growing as `N·(nu + n_s)`): a long horizon with many rows is
//! refused on them. The setup's norms are
//! quadratic in `N` too (`m · N·n²` flops); every other term is linear.

use crate::constraints::Constraints;
use crate::das::Engine;
use mpc_condense::footprint::Footprint;
use mpc_traits::mpc::MpcSpec;

const F64: f64 = 8.0;

/// The estimate for `spec` with `nx` states and `nu` inputs (`spec` as validated by
/// [`MpcSpec::validate`]: another may panic), built `time_varying` or not (as
/// [`RiccatiMpc::new`](crate::RiccatiMpc::new)). Allocates the rows' table only: two bounds
/// per row and, with general rows, their row-major copy (`O(m + N·nc·n)` time and memory).
pub fn footprint(nx: usize, nu: usize, spec: &MpcSpec, time_varying: bool) -> Footprint {
    let cons = Constraints::new(spec, nx, nu);
    let (m, cap) = (cons.len() as f64, Engine::capacity(&cons) as f64);
    let (nxf, nuf, h) = (nx as f64, nu as f64, spec.horizon as f64);
    let ns = spec.n_soft() as f64;
    let n = nxf + nuf;
    let copies = if time_varying { 2.0 } else { 1.0 };
    let riccati = copies
        * (h * (2.0 * n * n + nxf * nxf + 2.0 * nxf * nuf + nuf * nuf)
            + (h + 1.0) * (n * n + 3.0 * nxf))
        + h * (7.0 * nuf + 2.0 * nxf + 3.0 * ns);
    let nst = spec.n_soft_terminal() as f64;
    let g = &spec.general;
    let r = spec.reference_dim(nx) as f64;
    let (nc, nt) = (g.nc() as f64, g.nt() as f64);
    let output = if g.output.is_some() {
        h * (n * n + nxf * nxf + nxf * nuf + nuf * nuf + n * r + r * r)
    } else {
        0.0
    };
    let rate = if g.rate_weight.is_some() {
        h * nuf * nuf + nuf * nuf
    } else {
        0.0
    };
    // The blocks live in every copy of the factorisation, the rest once.
    // The spec's G_k/H_k and the rows' row-major copy of them: 2·N·nc·n.
    let general = copies * output + rate * copies + 2.0 * h * nc * n + nt * nxf + h * r;
    // QP rows of the general rows and the terminal set (a soft row is two).
    let m_general =
        (h * g.soft_rows().len() as f64 + g.soft_terminal_rows().len() as f64) + h * nc + nt;
    // Trajectories (unconstrained, iterate; inputs, states, slacks out).
    let trajectories = 3.0 * h * n + 4.0 * (h * ns + nst);
    // Each member's half-solved gradients (`N · nu` a slot), the entering row's, and the
    // slots' two index lists (a word each).
    let gradients = (cap + 1.0) * h * nuf + 2.0 * cap;
    // lo, hi, norms (f64); position (usize); members and the two shifted sets (4 words each);
    // `ignored` (a byte).
    let rows = 4.0 * m + 4.0 * m + m / F64;
    let ldl = (cap + 1.0) * cap.max(1.0) + 8.0 * (cap + 1.0) + 4.0 * cap;
    Footprint {
        bytes: F64 * (riccati + general + trajectories + gradients + rows + ldl),
        transient_bytes: 0.0,
        setup_flops: h * (2.0 * n * n * n + 4.0 * nuf * n * n)
            + m * h * n * n
            + output / n.max(1.0) * n,
        cycle_flops: 4.0 * h * n * n + m + m_general * n + h * n * r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mpc_traits::mpc::{SlackPenalty, TerminalCost, Weights};

    fn spec(horizon: usize) -> MpcSpec {
        MpcSpec {
            horizon,
            weights: Weights {
                q: vec![1.0; 4],
                r: vec![0.1; 2],
                s: vec![0.1; 2],
            },
            terminal: TerminalCost::None,
            state_lower: vec![-3.0; 4],
            state_upper: vec![3.0; 4],
            soft_indices: vec![1, 3],
            slack: SlackPenalty {
                rho1: 10.0,
                rho2: 1.0,
            },
            input_lower: vec![-1.0; 2],
            input_upper: vec![1.0; 2],
            delta_lower: vec![-0.1; 2],
            delta_upper: vec![0.1; 2],
            general: Default::default(),
        }
    }

    #[test]
    fn the_working_set_factor_makes_long_horizons_quadratic() {
        let (short, long) = (
            footprint(4, 2, &spec(100), false),
            footprint(4, 2, &spec(10_000), false),
        );
        assert!(
            long.bytes > 5e9,
            "N = 10 000 needs gigabytes: {}",
            long.bytes
        );
        // 100× the horizon, ~10⁴× the memory once the factor dominates.
        assert!(long.bytes / short.bytes > 2e3);
        assert!(long.setup_flops > short.setup_flops);
    }

    #[test]
    fn general_terms_are_counted() {
        use mpc_traits::terms::{GeneralRows, OutputCost, PerStage};
        use nalgebra::DMatrix;
        let mut s = spec(50);
        let plain = footprint(4, 2, &s, true);
        s.general.output = Some(OutputCost::tracking(
            DMatrix::from_element(2, 4, 1.0),
            DMatrix::identity(2, 2),
        ));
        s.general.rows = Some(GeneralRows {
            g: PerStage::same(DMatrix::from_element(12, 4, 1.0)),
            h: None,
            lower: PerStage::same(vec![-1.0; 12]),
            upper: PerStage::same(vec![1.0; 12]),
            soft: vec![],
        });
        s.validate(4, 2).unwrap();
        let general = footprint(4, 2, &s, true);
        assert!(general.bytes > plain.bytes + 8.0 * 50.0 * 12.0 * 6.0);
        assert!(general.cycle_flops > plain.cycle_flops);
    }
}
