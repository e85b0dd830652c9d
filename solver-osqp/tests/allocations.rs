//! What a real-time cycle — `update_linear_term` + `update_bounds` + `warm_start` + `solve` +
//! reading the solution — does on the heap after setup, counted on both sides:
//!
//! - **Rust side** with `allocation-counter` (the workspace's counter, installed as this
//!   binary's `#[global_allocator]`);
//! - **C side** by interposing the C allocator in this test binary: [`c_heap`] defines
//!   `malloc`, `calloc`, `realloc`, `free` (and the aligned variants), which the linker
//!   resolves OSQP's C calls (and Rust's `System` allocator) to; each counts while armed and
//!   forwards to glibc's `__libc_*` implementation.
//!
//! Asserted: with `polish` off a cycle makes **zero** heap calls, C included; with `polish` on
//! the Rust side is still zero, the C side allocates a fixed, non-zero number of blocks per
//! solve (the reduced KKT system OSQP 0.6 builds in every polish; printed) and frees them
//! all — which is why [`QpSolver::allocates_in_solve`] returns the `polish` setting. A
//! self-check first proves the interposition sees OSQP's C `malloc` (setup allocates in C).
//!
//! The binary is its own `main` (no libtest threads): the counters are process-wide and only
//! this thread runs while they are armed. Arguments `[cycles] [polish|no-polish]` run one
//! mode for a given number of cycles (e.g. under valgrind, whose own counts agree).
//!
//! Linux/glibc only (the `__libc_*` entry points); elsewhere it says so and passes.

#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod glibc {
    use allocation_counter::measure;
    use mpc_traits::conformance::{random_qp, SplitMix64};
    use mpc_traits::qp::{QpBounds, QpProblem};
    use mpc_traits::solver::{DualWarmStart, QpSettings, QpSolver, SolverStatus};
    use solver_osqp::OsqpSolver;

    mod c_heap {
        //! The C allocator, interposed: counts while [`ARMED`], forwards to glibc.
        use std::ffi::c_void;
        use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};

        extern "C" {
            fn __libc_malloc(size: usize) -> *mut c_void;
            fn __libc_calloc(n: usize, size: usize) -> *mut c_void;
            fn __libc_realloc(p: *mut c_void, size: usize) -> *mut c_void;
            fn __libc_free(p: *mut c_void);
            fn __libc_memalign(align: usize, size: usize) -> *mut c_void;
        }

        static ARMED: AtomicBool = AtomicBool::new(false);
        static ALLOCS: AtomicU64 = AtomicU64::new(0);
        static FREES: AtomicU64 = AtomicU64::new(0);
        static BYTES: AtomicU64 = AtomicU64::new(0);

        fn on_alloc(size: usize) {
            if ARMED.load(Relaxed) {
                ALLOCS.fetch_add(1, Relaxed);
                BYTES.fetch_add(size as u64, Relaxed);
            }
        }

        /// Heap calls counted (allocations — a `realloc` is one —, frees, bytes requested).
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct Counts {
            pub allocs: u64,
            pub frees: u64,
            pub bytes: u64,
        }

        /// The counts so far (reading them does not allocate).
        pub fn now() -> Counts {
            Counts {
                allocs: ALLOCS.load(Relaxed),
                frees: FREES.load(Relaxed),
                bytes: BYTES.load(Relaxed),
            }
        }

        impl std::ops::Sub for Counts {
            type Output = Counts;
            fn sub(self, o: Counts) -> Counts {
                Counts {
                    allocs: self.allocs - o.allocs,
                    frees: self.frees - o.frees,
                    bytes: self.bytes - o.bytes,
                }
            }
        }

        /// Runs `f` with the counters armed; returns its value and what it did on the C heap
        /// (Rust's allocations included: `System` calls `malloc` too).
        pub fn measure<T>(f: impl FnOnce() -> T) -> (T, Counts) {
            let before = now();
            ARMED.store(true, Relaxed);
            let out = f();
            ARMED.store(false, Relaxed);
            (out, now() - before)
        }

        /// Arms the counters for a loop that reads [`now`] between its steps.
        pub fn arm(on: bool) {
            ARMED.store(on, Relaxed);
        }

        #[no_mangle]
        pub unsafe extern "C" fn malloc(size: usize) -> *mut c_void {
            on_alloc(size);
            __libc_malloc(size)
        }

        #[no_mangle]
        pub unsafe extern "C" fn calloc(n: usize, size: usize) -> *mut c_void {
            on_alloc(n.saturating_mul(size));
            __libc_calloc(n, size)
        }

        #[no_mangle]
        pub unsafe extern "C" fn realloc(p: *mut c_void, size: usize) -> *mut c_void {
            on_alloc(size);
            __libc_realloc(p, size)
        }

        #[no_mangle]
        pub unsafe extern "C" fn free(p: *mut c_void) {
            if !p.is_null() && ARMED.load(Relaxed) {
                FREES.fetch_add(1, Relaxed);
            }
            __libc_free(p)
        }

        #[no_mangle]
        pub unsafe extern "C" fn memalign(align: usize, size: usize) -> *mut c_void {
            on_alloc(size);
            __libc_memalign(align, size)
        }

        #[no_mangle]
        pub unsafe extern "C" fn aligned_alloc(align: usize, size: usize) -> *mut c_void {
            on_alloc(size);
            __libc_memalign(align, size)
        }

        #[no_mangle]
        pub unsafe extern "C" fn posix_memalign(
            out: *mut *mut c_void,
            align: usize,
            size: usize,
        ) -> i32 {
            on_alloc(size);
            let p = __libc_memalign(align, size);
            if p.is_null() {
                return 12; // ENOMEM
            }
            *out = p;
            0
        }
    }

    /// An MPC-sized problem: 40 variables, 60 rows, random bounds (equalities included).
    fn problem() -> QpProblem {
        random_qp(7, 40, 60)
    }

    fn settings(polish: bool) -> QpSettings {
        QpSettings {
            polish,
            eps_abs: 1e-6,
            eps_rel: 1e-6,
            ..Default::default()
        }
    }

    /// What `cycles` cycles did on the heap.
    #[derive(Debug)]
    struct CycleHeap {
        solved: usize,
        /// Rust side: allocations, allocations minus frees.
        rust: (u64, i64),
        /// C side (Rust's included): totals, and the fewest / most allocations in one cycle.
        c: c_heap::Counts,
        c_per_cycle: (u64, u64),
    }

    /// Runs `cycles` update + warm start + solve cycles after setup and counts their heap calls.
    fn run(polish: bool, cycles: usize) -> CycleHeap {
        let problem = problem();
        let mut solver = OsqpSolver::setup(&problem, &settings(polish)).unwrap();
        assert_eq!(solver.allocates_in_solve(), polish);
        solver.solve();

        // Everything the cycle needs is allocated before counting starts.
        let mut rng = SplitMix64::new(1);
        let mut q = problem.q.clone();
        let (mut l, mut u) = (problem.l.clone(), problem.u.clone());
        let mut z = vec![0.0; problem.n()];
        let mut yb = vec![0.0; problem.n()];
        let mut yr = vec![0.0; problem.m()];
        let mut solved = 0;
        let (mut fewest, mut most) = (u64::MAX, 0);
        let start = c_heap::now();

        c_heap::arm(true);
        let stats = measure(|| {
            for _ in 0..cycles {
                let before = c_heap::now();
                for v in q.iter_mut() {
                    *v += rng.uniform(-0.05, 0.05);
                }
                // Shift every finite row bound a little (same finiteness, intervals stay intervals).
                let shift = rng.uniform(-0.02, 0.02);
                for (lo, hi) in l.iter_mut().zip(u.iter_mut()) {
                    *lo += shift;
                    *hi += shift;
                }
                solver.update_linear_term(&q).unwrap();
                let bounds = QpBounds {
                    lb: &problem.lb,
                    ub: &problem.ub,
                    l: &l,
                    u: &u,
                };
                solver.update_bounds(bounds).unwrap();
                let duals = DualWarmStart {
                    bounds: &yb,
                    rows: &yr,
                };
                solver.warm_start(&z, Some(duals)).unwrap();
                if solver.solve().status == SolverStatus::Solved {
                    solved += 1;
                }
                z.copy_from_slice(solver.primal());
                yb.copy_from_slice(solver.dual_bounds());
                yr.copy_from_slice(solver.dual_rows());
                let n = (c_heap::now() - before).allocs;
                fewest = fewest.min(n);
                most = most.max(n);
            }
        });
        c_heap::arm(false);
        CycleHeap {
            solved,
            rust: (stats.count_total, stats.count_current),
            c: c_heap::now() - start,
            c_per_cycle: (fewest, most),
        }
    }

    /// The interposer must see OSQP's own C allocations: setup mallocs its workspace in C.
    fn check_interposition_sees_osqp() {
        let problem = problem();
        let mut rust = None;
        let (solver, c) = c_heap::measure(|| {
            let mut solver = None;
            rust = Some(measure(|| {
                solver = Some(OsqpSolver::setup(&problem, &settings(false)).unwrap());
            }));
            solver
        });
        let rust = rust.unwrap();
        let c_only = c.allocs - rust.count_total;
        println!(
            "self-check: OSQP setup made {} heap allocations, {} of them from Rust, {c_only} from C",
            c.allocs, rust.count_total
        );
        assert!(
            c_only > 0,
            "the malloc interposer saw no C allocation in OSQP's setup: the C-side counts below would prove nothing"
        );
        drop(solver);
    }

    pub fn main() {
        let cycles = std::env::args()
            .nth(1)
            .and_then(|a| a.parse().ok())
            .unwrap_or(200);
        // Optional second argument `polish` / `no-polish` runs one mode only.
        let modes: &[bool] = match std::env::args().nth(2).as_deref() {
            Some("polish") => &[true],
            Some("no-polish") => &[false],
            _ => &[false, true],
        };
        check_interposition_sees_osqp();
        for &polish in modes {
            let h = run(polish, cycles);
            println!(
                "osqp (polish = {polish}): {cycles} cycles, {} solved; Rust heap: {} allocations, {} net; \
                 C heap: {} allocations ({} bytes), {} frees, {}..={} allocations per cycle",
                h.solved, h.rust.0, h.rust.1, h.c.allocs, h.c.bytes, h.c.frees, h.c_per_cycle.0, h.c_per_cycle.1
            );
            assert_eq!(h.solved, cycles, "every cycle should solve");
            assert_eq!(
                h.rust,
                (0, 0),
                "the Rust side of a cycle must neither allocate nor free"
            );
            if polish {
                // Polishing allocates in C in every solve (which is what `allocates_in_solve`
                // reports) and frees what it allocated.
                assert!(
                    h.c_per_cycle.0 > 0,
                    "every polished solve allocates in C (OSQP 0.6 builds the reduced KKT system)"
                );
                assert_eq!(h.c.allocs, h.c.frees, "polishing frees what it allocates");
            } else {
                assert_eq!(
                    (h.c.allocs, h.c.frees),
                    (0, 0),
                    "without polishing a cycle must make no heap call at all, C included"
                );
            }
        }
        println!("osqp allocation test: ok");
    }
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn main() {
    glibc::main();
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn main() {
    println!(
        "osqp allocation test: not run (counting C malloc needs glibc's __libc_* entry points)"
    );
}
