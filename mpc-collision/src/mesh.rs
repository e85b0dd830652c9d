//! Bounding capsules of point sets (mesh vertices, box corners) and the STL reader behind
//! them.
//!
//! The capsule's axis is the principal axis of the points (the eigenvector of their
//! covariance with the largest eigenvalue) through the centre of their extent across it; the
//! radius is the largest distance of a point from that axis; the segment is the shortest on
//! the axis that keeps every point within the radius. A convex capsule that holds every vertex
//! holds their convex hull, so the whole mesh: the result is conservative, never tight.

use crate::error::CollisionError;
use crate::shapes::Capsule;
use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};
use std::path::Path;

/// The bounding capsule of `points` (described above); `None` for an empty slice or a
/// non-finite point. `O(p)` in the points, no allocation.
pub fn bounding_capsule(points: &[Point3<f64>]) -> Option<Capsule> {
    if points.is_empty() || !points.iter().all(|p| p.iter().all(|x| x.is_finite())) {
        return None;
    }
    let n = points.len() as f64;
    let centroid = points.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let v = p.coords - centroid;
        cov += v * v.transpose();
    }
    let eig = SymmetricEigen::new(cov / n);
    let axis_col = eig.eigenvalues.imax();
    let u: Vector3<f64> = eig.eigenvectors.column(axis_col).normalize();
    let (v, w) = (
        eig.eigenvectors.column((axis_col + 1) % 3).normalize(),
        eig.eigenvectors.column((axis_col + 2) % 3).normalize(),
    );
    // Centre the axis across it at the middle of the points' extent along v and w.
    let range = |dir: &Vector3<f64>| {
        points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let x = dir.dot(&(p.coords - centroid));
                (lo.min(x), hi.max(x))
            })
    };
    let (vl, vh) = range(&v);
    let (wl, wh) = range(&w);
    let origin = centroid + v * (0.5 * (vl + vh)) + w * (0.5 * (wl + wh));
    let radial = |p: &Point3<f64>| {
        let x = p.coords - origin;
        let t = u.dot(&x);
        (t, (x - u * t).norm())
    };
    let radius = points.iter().map(|p| radial(p).1).fold(0.0, f64::max);
    // Each point is covered if its axial coordinate is within √(r² − ρ²) of the segment.
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        let (t, rho) = radial(p);
        let slack = (radius * radius - rho * rho).max(0.0).sqrt();
        t0 = t0.min(t + slack);
        t1 = t1.max(t - slack);
    }
    if t0 > t1 {
        // A ball covers them: any axial position in [t1, t0].
        let m = 0.5 * (t0 + t1);
        (t0, t1) = (m, m);
    }
    // Rounding in the square roots: grow by a hair so every vertex is inside.
    let radius = radius * (1.0 + 1e-12) + 1e-12;
    Some(Capsule {
        a: Point3::from(origin + u * t0),
        b: Point3::from(origin + u * t1),
        radius,
    })
}

/// The vertices of an STL file (binary or ASCII), in the file's units; an unreadable or
/// malformed file is [`CollisionError::Io`] naming it. Allocates (setup time), `O(v)` in the
/// vertices.
pub fn read_stl_vertices(path: &Path) -> Result<Vec<Point3<f64>>, CollisionError> {
    let io = |e: std::io::Error| CollisionError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut file = std::fs::File::open(path).map_err(io)?;
    let mesh = stl_io::read_stl(&mut file).map_err(io)?;
    Ok(mesh
        .vertices
        .iter()
        .map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect())
}
