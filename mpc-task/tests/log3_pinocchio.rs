//! The SO(3) logarithm against Pinocchio's `log3` (PyPI `pin`) over the whole range, near
//! and at π included. Without Pinocchio the test fails in CI and says SKIPPED elsewhere (the
//! workspace's one policy, `mpc_traits::conformance::reference_tool`).

use mpc_task::so3::{exp3, log3};
use mpc_traits::conformance::reference_tool;
use nalgebra::{Matrix3, Vector3};

const PIP: &str = "python3 -m pip install pin";

const SCRIPT: &str = r#"
import sys
import numpy as np
import pinocchio as pin
for line in sys.stdin.read().splitlines():
    R = np.array([float(x) for x in line.split()]).reshape(3, 3)
    print(' '.join(repr(float(x)) for x in pin.log3(R)))
"#;

fn rotations() -> Vec<Matrix3<f64>> {
    let pi = std::f64::consts::PI;
    let axes = [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.2, -0.7, 0.6),
        Vector3::new(-0.5, 0.5, 0.7),
    ];
    let angles = [
        0.0,
        1e-9,
        1e-5,
        0.2,
        1.0,
        1.6,
        2.4,
        3.0,
        pi - 1e-4,
        pi - 1e-7,
        pi,
    ];
    axes.iter()
        .flat_map(|a| angles.iter().map(move |t| exp3(&(a.normalize() * *t))))
        .collect()
}

#[test]
fn log3_matches_pinocchio() {
    if !reference_tool::python_modules(&["pinocchio", "numpy"], PIP) {
        return;
    }
    let rs = rotations();
    let input: String = rs
        .iter()
        .map(|r| {
            let row_major: Vec<String> = r.transpose().iter().map(|x| format!("{x:e}")).collect();
            row_major.join(" ") + "\n"
        })
        .collect();
    let text = reference_tool::python_output(SCRIPT, &input);
    let mut worst: f64 = 0.0;
    for (r, line) in rs.iter().zip(text.lines()) {
        let v: Vec<f64> = line.split(' ').map(|x| x.parse().unwrap()).collect();
        let theirs = Vector3::new(v[0], v[1], v[2]);
        let ours = log3(r);
        // At exactly π, ω and −ω are both logarithms.
        let err = (ours - theirs)
            .norm()
            .min(if theirs.norm() > std::f64::consts::PI - 1e-6 {
                (ours + theirs).norm()
            } else {
                f64::INFINITY
            });
        assert!(err < 1e-12, "R = {r}: ours {ours}, Pinocchio {theirs}");
        worst = worst.max(err);
    }
    eprintln!("largest difference from Pinocchio's log3: {worst:.1e}");
}
