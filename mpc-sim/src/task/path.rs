//! The tool paths of the task scenarios — a circle (`cartesian`, `obstacle`) and a line that
//! dips (`table`) — the joint-space fold of `self_collision`, and the arms' start poses and
//! tool frames.

use model_urdf::RigidBodyModel;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// A well-conditioned start pose (at rest) for the arms whose mid-range is stretched out or
/// singular, by the URDF's robot name: the UR5 (`ur5`: `[0, −1.2, 1.5, −1.87, −1.57, 0]`,
/// shoulder lifted, elbow bent, the tool pointing down about 0.62 m in front of the base and
/// 0.29 m up) and the xArm7 (`UF_ROBOT`: `[0, −0.3, 0, 1.0, 0, 1.3, 0]`, shoulder and elbow
/// bent, the wrist pitched so that the tool points down 0.39 m in front and 0.45 m up). Both
/// keep away from the wrist, elbow and shoulder singularities: the smallest singular value of
/// the tool's 6 × n Jacobian is about 0.2 at the start (0.22 and 0.20; the largest about 1.9).
/// `None` for other arms (their mid-range is used).
pub fn start_pose(robot_name: &str) -> Option<Vec<f64>> {
    match robot_name {
        "ur5" => Some(vec![0.0, -1.2, 1.5, -1.87, -1.57, 0.0]),
        "UF_ROBOT" => Some(vec![0.0, -0.3, 0.0, 1.0, 0.0, 1.3, 0.0]),
        _ => None,
    }
}

/// The far end of the `self_collision` scenario's fold for the arms that have one, by the
/// URDF's robot name: the xArm7 (`UF_ROBOT`): `[0, 1.75, 0, 0.6, 0, 0.125, 0]` from its
/// [`start_pose`] — the shoulder pitched far forward with the elbow nearly straight, which
/// brings the forearm down into the base (its capsules 5 cm deep in the base's and the
/// shoulder's there). `None` for other arms (then `sim.task.self_collision.target` must be
/// given).
pub fn fold_target(robot_name: &str) -> Option<Vec<f64>> {
    match robot_name {
        "UF_ROBOT" => Some(vec![0.0, 1.75, 0.0, 0.6, 0.0, 0.125, 0.0]),
        _ => None,
    }
}

/// The tool frame when none is given: the UR5's `tool0`, the xArm7's (`UF_ROBOT`)
/// `link_eef`, else the last moving joint's child link.
pub fn default_tool(model: &RigidBodyModel) -> String {
    let chain = model.chain();
    match chain.robot_name.as_str() {
        "ur5" => "tool0".into(),
        "UF_ROBOT" => "link_eef".into(),
        _ => chain
            .joints
            .last()
            .map(|j| j.child_link.clone())
            .unwrap_or_default(),
    }
}

/// The horizontal unit vector across the line from the base to `start` (in the vertical
/// plane through `start` that faces the base): the circle's and the line's first axis.
fn across(start: &Vector3<f64>) -> Vector3<f64> {
    let radial = Vector3::new(start.x, start.y, 0.0);
    let radial = if radial.norm() > 1e-6 {
        radial.normalize()
    } else {
        Vector3::x()
    };
    Vector3::z().cross(&radial)
}

/// A circle in the vertical plane through the start position that faces the arm's base
/// (spanned by the horizontal direction across the base-to-start line and the world's `z`),
/// through the start at `t = 0`; the phase rate ramps up from 0 over `ramp` s along a half
/// cosine, so that the path starts at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CirclePath {
    centre: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    radius: f64,
    omega: f64,
    ramp: f64,
}

impl CirclePath {
    /// The circle through `start` of `radius` (m) at `frequency` (revolutions per second),
    /// its phase rate ramped up over `ramp` s (`≤ 0`: no ramp).
    pub fn new(start: &Vector3<f64>, radius: f64, frequency: f64, ramp: f64) -> Self {
        let e1 = across(start);
        Self {
            centre: start - radius * e1,
            e1,
            e2: Vector3::z(),
            radius,
            omega: 2.0 * PI * frequency,
            ramp,
        }
    }

    /// The phase at `t`: `ω s(t)`, `ṡ` rising from 0 to 1 over the ramp.
    fn phase(&self, t: f64) -> f64 {
        let tr = self.ramp;
        let s = if tr <= 0.0 {
            t
        } else if t < tr {
            0.5 * t - tr / (2.0 * PI) * (PI * t / tr).sin()
        } else {
            0.5 * tr + (t - tr)
        };
        self.omega * s.max(0.0)
    }

    /// The point at angle `phi` (rad) along the circle from the start.
    pub fn at_angle(&self, phi: f64) -> Vector3<f64> {
        self.centre + self.radius * (phi.cos() * self.e1 + phi.sin() * self.e2)
    }

    /// The position at `t`.
    pub fn position(&self, t: f64) -> Vector3<f64> {
        self.at_angle(self.phase(t))
    }
}

/// A line from the start across the base-to-start line (horizontal), `length` m long,
/// travelled from `start_time` over `duration` s (a half-cosine profile, at rest at both
/// ends), whose height dips by `dip · sin²(π u)` below the start's at the fraction `u`
/// travelled — the deepest point, `dip` m down, half-way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DipLine {
    start: Vector3<f64>,
    e1: Vector3<f64>,
    length: f64,
    dip: f64,
    start_time: f64,
    duration: f64,
}

impl DipLine {
    /// The line of the type docs.
    pub fn new(
        start: &Vector3<f64>,
        length: f64,
        dip: f64,
        start_time: f64,
        duration: f64,
    ) -> Self {
        Self {
            start: *start,
            e1: across(start),
            length,
            dip,
            start_time,
            duration,
        }
    }

    /// The position at `t`.
    pub fn position(&self, t: f64) -> Vector3<f64> {
        let x = ((t - self.start_time) / self.duration.max(1e-9)).clamp(0.0, 1.0);
        let u = 0.5 - 0.5 * (PI * x).cos();
        let s = (PI * u).sin();
        self.start + self.length * u * self.e1 - self.dip * s * s * Vector3::z()
    }
}

/// A joint-space reference out and back: from `from` to `to` over `travel` s from
/// `start_time` (a half-cosine profile, at rest at both ends), held there for `hold` s, back
/// to `from` over `travel` s, then held at `from`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointFold {
    /// The start (and end) joint positions, rad.
    pub from: Vec<f64>,
    /// The far end, rad.
    pub to: Vec<f64>,
    /// When it sets off, s.
    pub start_time: f64,
    /// How long each way takes, s.
    pub travel: f64,
    /// How long it stays at the far end, s.
    pub hold: f64,
}

impl JointFold {
    /// The fraction `s(t)` of the way from `from` to `to`, and its rate `ṡ(t)` (1/s).
    fn progress(&self, t: f64) -> (f64, f64) {
        let tr = self.travel.max(1e-9);
        let ramp = |x: f64| {
            let x = x / tr;
            if (0.0..=1.0).contains(&x) {
                (0.5 - 0.5 * (PI * x).cos(), 0.5 * PI / tr * (PI * x).sin())
            } else {
                (x.clamp(0.0, 1.0), 0.0)
            }
        };
        let back = self.start_time + tr + self.hold;
        if t < back {
            ramp(t - self.start_time)
        } else {
            let (s, v) = ramp(t - back);
            (1.0 - s, -v)
        }
    }

    /// The joint positions at `t` into `q` (as many as `from` has). No allocation.
    pub fn position(&self, t: f64, q: &mut [f64]) {
        let (s, _) = self.progress(t);
        for ((q, a), b) in q.iter_mut().zip(&self.from).zip(&self.to) {
            *q = a + (b - a) * s;
        }
    }

    /// The reference state at `t` in the interleaved order `[q₁, q̇₁, q₂, q̇₂, …]` into `x`
    /// (twice as many values as `from` has). No allocation.
    pub fn state(&self, t: f64, x: &mut [f64]) {
        let (s, v) = self.progress(t);
        for ((x, a), b) in x.chunks_exact_mut(2).zip(&self.from).zip(&self.to) {
            x[0] = a + (b - a) * s;
            x[1] = (b - a) * v;
        }
    }
}

/// A scenario's tool path: where the tool is to be at `t`, its orientation held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolPath {
    /// The positions.
    pub shape: PathShape,
    /// The orientation held (the start's, or `sim.task.orientation`).
    pub orientation: UnitQuaternion<f64>,
}

/// The positions of a [`ToolPath`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathShape {
    /// A circle.
    Circle(CirclePath),
    /// A line that dips.
    Line(DipLine),
}

impl ToolPath {
    /// `shape`, holding the orientation of `rotation` (the start's).
    pub fn new(shape: PathShape, rotation: &Matrix3<f64>) -> Self {
        Self {
            shape,
            orientation: UnitQuaternion::from_matrix(rotation),
        }
    }

    /// The position at `t`.
    pub fn position(&self, t: f64) -> Vector3<f64> {
        match &self.shape {
            PathShape::Circle(c) => c.position(t),
            PathShape::Line(l) => l.position(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paths_start_at_the_start_and_move_as_documented() {
        let start = Vector3::new(0.5, 0.0, 0.3);
        let c = CirclePath::new(&start, 0.1, 0.2, 1.0);
        assert!((c.position(0.0) - start).norm() < 1e-12);
        // Half a revolution after the ramp: the far side, 2r away, same height.
        let t = 1.0 + 0.5 / 0.2 - 0.5;
        let far = c.position(t);
        assert!(((far - start).norm() - 0.2).abs() < 1e-9, "{far}");
        assert!((far.z - start.z).abs() < 1e-9);
        // The plane faces the base: the motion is across (y), not towards it (x).
        assert!((far.x - start.x).abs() < 1e-9);
        let l = DipLine::new(&start, 0.2, 0.1, 0.5, 4.0);
        assert!((l.position(0.0) - start).norm() < 1e-12);
        let mid = l.position(2.5);
        assert!((mid.z - (start.z - 0.1)).abs() < 1e-12, "{mid}");
        let end = l.position(10.0);
        assert!(((end - start).norm() - 0.2).abs() < 1e-12 && (end.z - start.z).abs() < 1e-12);
    }

    #[test]
    fn the_fold_goes_out_holds_and_comes_back_with_its_velocity() {
        let fold = JointFold {
            from: vec![0.0, 1.0],
            to: vec![2.0, 1.0],
            start_time: 0.5,
            travel: 1.0,
            hold: 0.5,
        };
        let mut x = [0.0; 4];
        for (t, q0) in [
            (0.0, 0.0),
            (1.0, 1.0),
            (1.5, 2.0),
            (2.0, 2.0),
            (2.5, 1.0),
            (9.0, 0.0),
        ] {
            fold.state(t, &mut x);
            assert!(
                (x[0] - q0).abs() < 1e-12 && x[2] == 1.0 && x[3] == 0.0,
                "{t}: {x:?}"
            );
        }
        // The velocity is the position's derivative, out and back.
        for t in [0.7, 1.2, 2.3] {
            let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
            fold.state(t - 1e-6, &mut a);
            fold.state(t + 1e-6, &mut b);
            fold.state(t, &mut x);
            assert!(((b[0] - a[0]) / 2e-6 - x[1]).abs() < 1e-6, "{t}");
        }
    }
}
