//! Paper step 1 (end) / step 3 input: centroid and principal axis of the
//! object's points by principal component analysis, eq. (1)–(2).
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::geom::{Matrix3, Point3, Vector3};

/// Centroid, covariance and sorted eigenpairs of a point set (paper eq. 1–2).
///
/// All in the frame of the input points (the world frame in the planner),
/// metres and square metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    /// Eq. (1): P_centroid = (1/n) Σ χ_i, metres.
    pub centroid: Point3,
    /// Eq. (2): the covariance matrix s, with the population normalisation
    /// 1/n (the paper leaves 1/n or 1/(n−1) open; the scale does not move the
    /// eigenvectors and 1/n keeps one point's covariance at zero), m².
    pub covariance: Matrix3,
    /// Eigenvalues λ1 ≥ λ2 ≥ λ3, m². nalgebra returns them unordered, we sort.
    pub eigenvalues: [f64; 3],
    /// Unit eigenvectors μ1, μ2, μ3 matching `eigenvalues`; μ1 is the principal
    /// axis direction, with an arbitrary sign (the object frame fixes it).
    pub eigenvectors: [Vector3; 3],
}

/// Why no principal axis could be found (paper risk 1).
#[derive(Debug, Clone, PartialEq)]
pub enum PcaFailure {
    /// Fewer points than [`super::PlannerParams::min_points`].
    TooFewPoints {
        /// Points given.
        points: usize,
        /// The minimum.
        min_points: usize,
    },
    /// All points coincide (λ1 is zero to rounding).
    Coincident,
    /// λ1 is not clearly larger than λ2: λ1 < ratio · λ2, so the axis is
    /// ill-defined (a sphere, a square face).
    Ambiguous {
        /// λ1 / λ2.
        ratio: f64,
        /// The required minimum.
        min_ratio: f64,
    },
}

impl std::fmt::Display for PcaFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PcaFailure::TooFewPoints { points, min_points } => {
                write!(f, "{points} points, fewer than min_points = {min_points}")
            }
            PcaFailure::Coincident => write!(f, "all points coincide"),
            PcaFailure::Ambiguous { ratio, min_ratio } => {
                write!(f, "λ1/λ2 = {ratio:.3} < min_eigen_ratio = {min_ratio}")
            }
        }
    }
}

/// Eq. (1)–(2): centroid, covariance and eigen-decomposition, no checks.
///
/// Returns `None` for an empty slice. The covariance is accumulated about a
/// first-pass centroid (two passes), so clouds far from the origin (1e9 m)
/// lose no precision to cancellation.
pub fn principal_components(points: &[Point3]) -> Option<Pca> {
    components_and_scale(points).map(|(pca, _)| pca)
}

/// [`principal_components`] and the coordinate scale of [`principal_axis`] (the largest
/// coordinate magnitude, at least 1e-300), found in the centroid's pass.
fn components_and_scale(points: &[Point3]) -> Option<(Pca, f64)> {
    if points.is_empty() {
        return None;
    }
    let n = points.len() as f64;
    // eq. (1)
    let (sum, scale) = points
        .iter()
        .fold((Vector3::zeros(), 0.0f64), |(acc, scale), p| {
            (acc + p.coords, scale.max(p.coords.amax()))
        });
    let scale = scale.max(1e-300);
    let centroid = Point3::from(sum / n);
    // eq. (2), population normalisation 1/n
    let mut c = [0.0f64; 6]; // xx, xy, xz, yy, yz, zz
    for p in points {
        let d = p - centroid;
        c[0] += d.x * d.x;
        c[1] += d.x * d.y;
        c[2] += d.x * d.z;
        c[3] += d.y * d.y;
        c[4] += d.y * d.z;
        c[5] += d.z * d.z;
    }
    for v in &mut c {
        *v /= n;
    }
    let covariance = Matrix3::new(c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5]);
    let eigen = nalgebra::SymmetricEigen::new(covariance);
    let mut order = [0usize, 1, 2];
    // nalgebra gives no order: sort λ descending ourselves (ties by index,
    // deterministic).
    order.sort_by(|&a, &b| {
        eigen.eigenvalues[b]
            .partial_cmp(&eigen.eigenvalues[a])
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    let eigenvalues = order.map(|i| eigen.eigenvalues[i]);
    let eigenvectors = order.map(|i| {
        let v: Vector3 = eigen.eigenvectors.column(i).into_owned();
        let norm = v.norm();
        if norm > 0.0 { v / norm } else { Vector3::x() }
    });
    Some((
        Pca {
            centroid,
            covariance,
            eigenvalues,
            eigenvectors,
        },
        scale,
    ))
}

/// Paper risk 1: a principal axis, or why there is none.
///
/// Fails when there are fewer than `min_points` points, when all points
/// coincide (λ1 ≤ (1e-12 · coordinate scale)², rounding noise), or when
/// λ1 < `min_eigen_ratio` · λ2 (no clearly dominant direction).
pub fn principal_axis(
    points: &[Point3],
    min_points: usize,
    min_eigen_ratio: f64,
) -> Result<Pca, PcaFailure> {
    if points.len() < min_points.max(1) {
        return Err(PcaFailure::TooFewPoints {
            points: points.len(),
            min_points,
        });
    }
    let (pca, scale) = components_and_scale(points).ok_or(PcaFailure::TooFewPoints {
        points: 0,
        min_points,
    })?;
    let [l1, l2, _] = pca.eigenvalues;
    let floor = (1e-12 * scale).powi(2);
    if !(l1 > floor) {
        return Err(PcaFailure::Coincident);
    }
    let l2 = l2.max(0.0);
    if l1 < min_eigen_ratio * l2 {
        return Err(PcaFailure::Ambiguous {
            ratio: l1 / l2,
            min_ratio: min_eigen_ratio,
        });
    }
    Ok(pca)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A half-cylinder patch (radius 3 cm, 20 cm long) along a tilted axis:
    /// the principal axis is found within 1°.
    #[test]
    fn cylinder_patch_axis_within_one_degree() {
        let axis = Vector3::new(0.3, -0.2, 1.0).normalize();
        let u = axis.cross(&Vector3::x()).normalize();
        let v = axis.cross(&u);
        let centre = Point3::new(0.4, -0.1, 0.2);
        let mut points = Vec::new();
        for i in 0..80 {
            let t = -0.1 + 0.2 * i as f64 / 79.0;
            for j in 0..30 {
                let phi = std::f64::consts::PI * j as f64 / 29.0;
                points.push(centre + axis * t + (u * phi.cos() + v * phi.sin()) * 0.03);
            }
        }
        let pca = principal_axis(&points, 10, 1.2).expect("a clear axis");
        let angle = pca.eigenvectors[0].dot(&axis).abs().min(1.0).acos();
        assert!(
            angle.to_degrees() < 1.0,
            "axis off by {}°",
            angle.to_degrees()
        );
        assert!(pca.eigenvalues[0] >= pca.eigenvalues[1]);
        assert!(pca.eigenvalues[1] >= pca.eigenvalues[2]);
        // eq. (2) for a uniform segment of length L: λ1 = L²/12.
        assert!((pca.eigenvalues[0] - 0.04 / 12.0 * (81.0 / 79.0)).abs() < 2e-4);
    }

    #[test]
    fn hand_computed_covariance() {
        // Four points at (±1, ±2, 0): centroid 0, var x = 1, var y = 4 (1/n).
        let pts = [
            Point3::new(1.0, 2.0, 0.0),
            Point3::new(-1.0, 2.0, 0.0),
            Point3::new(1.0, -2.0, 0.0),
            Point3::new(-1.0, -2.0, 0.0),
        ];
        let pca = principal_components(&pts).expect("non-empty");
        assert!((pca.eigenvalues[0] - 4.0).abs() < 1e-12);
        assert!((pca.eigenvalues[1] - 1.0).abs() < 1e-12);
        assert!(pca.eigenvalues[2].abs() < 1e-12);
        assert!(pca.eigenvectors[0].y.abs() > 1.0 - 1e-12);
        assert!(pca.centroid.coords.norm() < 1e-12);
    }

    #[test]
    fn failures_of_risk_one() {
        let one = [Point3::new(1.0, 2.0, 3.0); 20];
        assert_eq!(principal_axis(&one, 10, 1.2), Err(PcaFailure::Coincident));
        assert!(matches!(
            principal_axis(&one[..3], 10, 1.2),
            Err(PcaFailure::TooFewPoints { points: 3, .. })
        ));
        // A square grid: λ1 = λ2.
        let square: Vec<Point3> = (0..100)
            .map(|i| Point3::new((i % 10) as f64, (i / 10) as f64, 0.0))
            .collect();
        assert!(matches!(
            principal_axis(&square, 10, 1.2),
            Err(PcaFailure::Ambiguous { .. })
        ));
    }
}
