//! The task-space `StageTerms` provider: each stage's `C_k` rows, offset and Cartesian rows
//! are the task's linearisation at that stage's planned state (point `k + age` of the plan,
//! the measured state without one), the pose reference folded into the offset; other rows
//! are left alone; bad structure and bad poses are refused naming the field.

use model_urdf::RigidBodyModel;
use mpc_task::stage_terms::task_general_terms;
use mpc_task::*;
use mpc_traits::terms::{GeneralTerms, StagePoint, StageTerms};
use nalgebra::DMatrix;

const URDF: &str = include_str!("../../rrbot/description/rrbot.urdf");
const N: usize = 5;

fn model() -> RigidBodyModel {
    RigidBodyModel::from_urdf_str(URDF).unwrap()
}

fn task(m: &RigidBodyModel) -> FrameTask {
    FrameTask::new(
        m,
        "tool_link",
        &[
            (TaskTerm::Position, [1e3; 3]),
            (TaskTerm::Orientation, [10.0; 3]),
        ],
    )
    .unwrap()
}

fn pose(k: usize) -> PoseReference {
    PoseReference::new([0.1 * k as f64, 0.1, 1.8], [1.0, 0.0, 0.0, 0.0]).unwrap()
}

/// Two general rows: row 0 belongs to someone else, row 1 to the provider's half-space.
fn provider(m: &RigidBodyModel) -> (TaskStageTerms, TaskPathWriter, GeneralTerms) {
    let t = task(m);
    let mut general = task_general_terms(&t, 4, 2, N);
    let at = TaskPlacement {
        output_start: 0,
        row_start: 1,
    };
    let (p, mut w) = TaskStageTerms::new(
        m.clone(),
        StateLayout::Interleaved,
        t,
        at,
        N,
        pose(0),
        &general,
    )
    .unwrap();
    let rows = CartesianRows::new(
        m,
        "tool_link",
        &[HalfSpace::above([0.0, 0.0, 1.5], [0.0, 0.0, 1.0])],
    )
    .unwrap();
    let p = p.with_rows(rows, &general).unwrap();
    for k in 0..N {
        let q = pose(k);
        w.set_pose(k, q.position.into(), [1.0, 0.0, 0.0, 0.0])
            .unwrap();
    }
    w.publish();
    // Someone else's row 0: a value the provider must not touch.
    for g in general.rows.as_mut().unwrap().g.values_mut() {
        g[(0, 2)] = 7.0;
    }
    (p, w, general)
}

/// The plan's states: point i is `x_{i+1}`.
fn plan() -> Vec<f64> {
    (0..N)
        .flat_map(|i| [0.1 + 0.05 * i as f64, 0.2, -0.3 + 0.02 * i as f64, -0.1])
        .collect()
}

fn expected(
    m: &RigidBodyModel,
    x: &[f64],
    k: usize,
) -> (DMatrix<f64>, Vec<f64>, DMatrix<f64>, f64) {
    let t = task(m);
    let mut ws = TaskWorkspace::new(m, StateLayout::Interleaved);
    ws.set_state(m, x).unwrap();
    let (mut y, mut c, mut r) = (vec![0.0; 6], DMatrix::zeros(6, 4), vec![0.0; 6]);
    t.linearize(m, &mut ws, &pose(k), &mut y, &mut c).unwrap();
    t.reference(&pose(k), &TwistReference::default(), &mut r)
        .unwrap();
    let cx = &c * nalgebra::DVector::from_column_slice(x);
    let e = (0..6).map(|i| y[i] - cx[i] - r[i]).collect();
    let rows = CartesianRows::new(
        m,
        "tool_link",
        &[HalfSpace::above([0.0, 0.0, 1.5], [0.0, 0.0, 1.0])],
    )
    .unwrap();
    let (mut g, mut h) = (DMatrix::zeros(1, 4), vec![0.0]);
    rows.linearize(m, &mut ws, &mut g, &mut h).unwrap();
    (c, e, g, h[0])
}

fn check(m: &RigidBodyModel, terms: &GeneralTerms, k: usize, x: &[f64]) {
    let (c, e, g, h) = expected(m, x, k);
    let o = terms.output.as_ref().unwrap();
    assert!((o.c.at(k) - &c).amax() < 1e-14, "C at stage {k}");
    let got = o.offset.as_ref().unwrap().at(k);
    for i in 0..6 {
        assert!(
            (got[i] - e[i]).abs() < 1e-14,
            "offset[{i}] at stage {k}: {} vs {}",
            got[i],
            e[i]
        );
    }
    let r = terms.rows.as_ref().unwrap();
    for j in 0..4 {
        assert!(
            (r.g.at(k)[(1, j)] - g[(0, j)]).abs() < 1e-14,
            "G row 1 at stage {k}"
        );
    }
    assert!((r.upper.at(k)[1] - h).abs() < 1e-14);
    assert_eq!(
        r.g.at(k)[(0, 2)],
        7.0,
        "another provider's row was overwritten"
    );
    assert_eq!(r.upper.at(k)[0], 0.0);
}

#[test]
fn each_stage_is_linearised_at_its_planned_state() {
    let m = model();
    let (mut p, _w, mut terms) = provider(&m);
    let x0 = [0.0, 0.0, 0.0, 0.0];
    let states = plan();
    for age in [0usize, 1, 3] {
        let at = StagePoint {
            x0: &x0,
            u_prev: &[0.0, 0.0],
            plan_states: &states,
            plan_inputs: &[0.0; 2 * N],
            age,
            keep_later_stages: false,
        };
        p.update(&at, &mut terms).unwrap();
        for k in 0..N {
            let i = (k + age).min(N - 1);
            check(&m, &terms, k, &states[4 * i..4 * i + 4]);
        }
    }
    // Without a plan: the measured state for every stage.
    let at = StagePoint {
        x0: &x0,
        u_prev: &[0.0, 0.0],
        plan_states: &[],
        plan_inputs: &[],
        age: 0,
        keep_later_stages: false,
    };
    p.update(&at, &mut terms).unwrap();
    for k in 0..N {
        check(&m, &terms, k, &x0);
    }
}

#[test]
fn the_linearised_output_is_the_tracking_error_to_first_order() {
    // C x + e = h(x) − ŷ near x̄ (the position part, linear in q to second order).
    let m = model();
    let (mut p, _w, mut terms) = provider(&m);
    let xbar = [0.3, 0.0, -0.2, 0.0];
    let at = StagePoint {
        x0: &xbar,
        u_prev: &[0.0, 0.0],
        plan_states: &[],
        plan_inputs: &[],
        age: 0,
        keep_later_stages: false,
    };
    p.update(&at, &mut terms).unwrap();
    let o = terms.output.as_ref().unwrap();
    let t = task(&m);
    let mut ws = TaskWorkspace::new(&m, StateLayout::Interleaved);
    for step in [1e-3, 1e-4] {
        let x = [0.3 + step, 0.0, -0.2 - step, 0.0];
        ws.set_positions(&m, &x).unwrap();
        let (mut y, mut c) = (vec![0.0; 6], DMatrix::zeros(6, 4));
        t.linearize(&m, &mut ws, &pose(2), &mut y, &mut c).unwrap();
        let lin =
            o.c.at(2) * nalgebra::DVector::from_column_slice(&x) + o.offset.as_ref().unwrap().at(2);
        for i in 0..6 {
            let truth = y[i] - if i < 3 { pose(2).position[i] } else { 0.0 };
            assert!(
                (lin[i] - truth).abs() < 10.0 * step * step,
                "output {i}, step {step}: {} vs {truth}",
                lin[i]
            );
        }
    }
}

#[test]
fn bad_structure_and_bad_poses_are_refused_naming_the_field() {
    let m = model();
    let t = task(&m);
    let at = TaskPlacement {
        output_start: 0,
        row_start: 0,
    };
    let mut general = task_general_terms(&t, 4, 0, N);
    general.output.as_mut().unwrap().offset = None;
    let e = TaskStageTerms::new(
        m.clone(),
        StateLayout::Interleaved,
        t.clone(),
        at,
        N,
        pose(0),
        &general,
    )
    .unwrap_err();
    assert!(e.to_string().contains("general.output.offset"), "{e}");
    let general = task_general_terms(&t, 4, 0, N);
    let shifted = TaskPlacement {
        output_start: 1,
        row_start: 0,
    };
    let e = TaskStageTerms::new(
        m.clone(),
        StateLayout::Interleaved,
        t.clone(),
        shifted,
        N,
        pose(0),
        &general,
    )
    .unwrap_err();
    assert!(e.to_string().contains("general.output.c"), "{e}");
    let (p, mut w) = TaskStageTerms::new(
        m.clone(),
        StateLayout::Interleaved,
        t,
        at,
        N,
        pose(0),
        &general,
    )
    .unwrap();
    let rows = CartesianRows::new(
        &m,
        "tool_link",
        &[HalfSpace::above([0.0; 3], [0.0, 0.0, 1.0])],
    )
    .unwrap();
    let e = p.with_rows(rows, &general).unwrap_err();
    assert!(e.to_string().contains("general.rows"), "{e}");
    let e = w.set_pose(3, [0.0; 3], [1.0, 1.0, 0.0, 0.0]).unwrap_err();
    assert!(
        e.to_string()
            .contains("`path[3].orientation` must be a unit quaternion"),
        "{e}"
    );
    let e = w
        .set_pose(3, [f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(e.to_string().contains("path[3].position"), "{e}");
    assert!(w.set_pose(N, [0.0; 3], [1.0, 0.0, 0.0, 0.0]).is_err());
    let e = FrameTask::new(&m, "tool_lnk", &[(TaskTerm::Position, [1.0; 3])]).unwrap_err();
    assert!(
        e.to_string().contains("`frame`") && e.to_string().contains("tool_link"),
        "{e}"
    );
}

#[test]
fn terms_that_are_not_per_stage_fail_the_cycle() {
    let m = model();
    let (mut p, _w, _) = provider(&m);
    let t = task(&m);
    let mut shared = task_general_terms(&t, 4, 2, 1); // one value for every stage
    let at = StagePoint {
        x0: &[0.0; 4],
        u_prev: &[0.0, 0.0],
        plan_states: &[],
        plan_inputs: &[],
        age: 0,
        keep_later_stages: false,
    };
    assert!(p.update(&at, &mut shared).is_err());
}

/// The cycle's point along `states`, keeping the later stages or not.
fn along(states: &[f64], keep: bool) -> StagePoint<'_> {
    StagePoint {
        x0: &[0.0; 4],
        u_prev: &[0.0, 0.0],
        plan_states: states,
        plan_inputs: &[0.0; 2 * N],
        age: 0,
        keep_later_stages: keep,
    }
}

/// Writes the path moved 1 mm along x and turned 1 mrad about z.
fn move_path(w: &mut TaskPathWriter) -> [f64; 4] {
    let turned = [(0.0005f64).cos(), 0.0, 0.0, (0.0005f64).sin()];
    for k in 0..N {
        let q = pose(k).position + nalgebra::Vector3::new(1e-3, 0.0, 0.0);
        w.set_pose(k, q.into(), turned).unwrap();
    }
    w.publish();
    turned
}

/// A cycle that keeps the model's later stages keeps the task's too: stages `1 … N−1` keep
/// `C_k` and their rows bitwise, their offsets follow the new path (the outputs evaluated
/// again at the stage's linearisation point: exactly the full linearisation's for the
/// position rows, to first order in the pose's change for the orientation rows); stage 0 is
/// linearised afresh; so is a stage whose planned state moved more than the tolerance.
#[test]
fn a_cycle_that_keeps_the_later_stages_moves_only_their_offsets() {
    let m = model();
    let (mut p, mut w, mut terms) = provider(&m);
    let states = plan();
    // Keeping before any linearisation linearises everything.
    p.update(&along(&states, true), &mut terms).unwrap();
    for k in 0..N {
        check(&m, &terms, k, &states[4 * k..4 * k + 4]);
    }
    let before = terms.clone();
    move_path(&mut w);
    // The plan moved a little everywhere, stage 0's and stage 3's points beyond the tolerance.
    let mut moved = states.clone();
    moved.iter_mut().for_each(|v| *v += 1e-3);
    moved[0] += 0.05;
    moved[12] += 0.05;
    p.update(&along(&moved, true), &mut terms).unwrap();
    // The reference: a provider that linearises every stage for the same path.
    let (mut full, mut w_full, _) = provider(&m);
    move_path(&mut w_full);
    let (o, o_before) = (
        terms.output.as_ref().unwrap(),
        before.output.as_ref().unwrap(),
    );
    for k in 0..N {
        let renewed = k == 0 || k == 3;
        let rows = |t: &GeneralTerms| t.rows.as_ref().unwrap().g.at(k).clone();
        if renewed {
            assert_ne!(o.c.at(k), o_before.c.at(k), "stage {k}: C renewed");
        } else {
            assert_eq!(o.c.at(k), o_before.c.at(k), "stage {k}: C kept bitwise");
            assert_eq!(rows(&terms), rows(&before), "stage {k}: rows kept bitwise");
        }
        // Linearised at the point the stage was linearised at, for the new path: the two
        // affine outputs `C x + e` agree there (the kept orientation rows' slope holds the
        // old pose's right Jacobian, so they differ away from it, to first order in the turn).
        let point = if renewed { &moved } else { &states };
        let xk = nalgebra::DVector::from_column_slice(&point[4 * k..4 * k + 4]);
        let mut one = before.clone();
        full.update(&along(point, false), &mut one).unwrap();
        let of = one.output.as_ref().unwrap();
        let y_full = of.c.at(k) * &xk + of.offset.as_ref().unwrap().at(k);
        let y = o.c.at(k) * &xk + o.offset.as_ref().unwrap().at(k);
        assert!((&y - &y_full).amax() < 1e-14, "stage {k}: {y} vs {y_full}");
        let e_full = of.offset.as_ref().unwrap().at(k);
        let e = o.offset.as_ref().unwrap().at(k);
        for i in 0..3 {
            assert!(
                (e[i] - e_full[i]).abs() < 1e-14,
                "stage {k}: position offset {i}"
            );
        }
    }
}
