//! Unit tests of [`super`] (`robustness`).

use super::*;

#[test]
fn perturbation_is_seeded_and_keeps_the_frame_orthonormal() {
    let approach = Vector3::new(0.3, -0.2, -0.9).normalize();
    let (o1, t1) = perturbation(7, 2, &approach, 0.005, 5f64.to_radians());
    let (o2, t2) = perturbation(7, 2, &approach, 0.005, 5f64.to_radians());
    assert_eq!((o1, t1), (o2, t2));
    let (o3, _) = perturbation(7, 3, &approach, 0.005, 5f64.to_radians());
    assert_ne!(o1, o3);
    // The tilt axis lies across the approach: the approach really turns by the angle.
    let turned = t1 * approach;
    assert!((turned.angle(&approach) - t1.angle()).abs() < 1e-9);
    // Over many samples, the spread matches the σ given (±15 %).
    let n = 2000;
    let (mut sum_sq, mut ang_sq) = (0.0, 0.0);
    for k in 0..n {
        let (o, t) = perturbation(11, k, &approach, 0.005, 5f64.to_radians());
        sum_sq += o.norm_squared() / 3.0;
        ang_sq += t.angle().powi(2);
    }
    let sigma = (sum_sq / n as f64).sqrt();
    let sigma_a = (ang_sq / n as f64).sqrt().to_degrees();
    assert!((sigma - 0.005).abs() < 0.00075, "σ_p = {sigma}");
    assert!((sigma_a - 5.0).abs() < 0.75, "σ_a = {sigma_a}°");
}
