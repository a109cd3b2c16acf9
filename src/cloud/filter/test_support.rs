//! Helpers shared by step 1's tests.

use crate::geom::Point3;
use rand::Rng;

/// Asserts `|a − b| ≤ tolerance` (metres).
#[track_caller]
pub fn assert_near(a: &Point3, b: &Point3, tolerance: f64) {
    assert!(
        (a - b).norm() <= tolerance,
        "{a:?} vs {b:?} (tolerance {tolerance})"
    );
}

/// A normal sample (Box–Muller), metres when `sigma` is.
pub fn gaussian(rng: &mut impl Rng, sigma: f64) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
