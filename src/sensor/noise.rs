//! Depth noise of a structured-light sensor (Kinect / Xtion), seeded per pixel.

use std::f64::consts::FRAC_PI_2;

use rand::RngCore;
use rand_distr::{Distribution, StandardNormal};

use super::error::SensorError;

/// Noise parameters of the Kinect model of Nguyen, Izadi & Lovell (2012), "Modeling Kinect
/// Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT, pp. 524–530:
///
/// - axial (along the optical axis): `σ_z(z, θ) = a + b (z − z0)² + c / √z · θ² / (π/2 − θ)²`
///   metres, with `a = 0.0012`, `b = 0.0019`, `z0 = 0.4` m, `c = 0.0001` (the paper fits the
///   first two terms for 10° ≤ θ ≤ 60° and adds the third for larger angles; we add it always,
///   it is below 0.03 mm under 30°);
/// - lateral (in the image): `σ_L(θ) = 0.8 + 0.035 θ / (π/2 − θ)` pixels;
///
/// with `z` the depth (metres) and `θ` the angle between the pixel ray and the surface normal.
/// The Xtion Pro Live of the paper uses the same PrimeSense structured-light design.
///
/// Simulation: the pixel ray is first cast without noise; a hit with `θ` beyond
/// `max_incidence_angle_rad` gives no return (structured-light sensors lose the projected
/// pattern at grazing incidence); otherwise the ray is recast through the pixel shifted by
/// `σ_L(θ)`-distributed offsets (so edges fray, as on the real sensor), and the depth of that
/// hit gets zero-mean Gaussian noise of `σ_z(z, θ)`. The disparity quantisation of the real
/// sensor is not modelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseParams {
    /// Constant term `a` of the axial noise, metres (default 0.0012).
    pub axial_const_m: f64,
    /// Quadratic coefficient `b` of the axial noise, 1/metre (default 0.0019).
    pub axial_quadratic_per_m: f64,
    /// Depth `z0` of the axial minimum, metres (default 0.4).
    pub axial_min_depth_m: f64,
    /// Coefficient `c` of the incidence term of the axial noise, metres^1.5 (default 0.0001).
    pub axial_angle_coeff: f64,
    /// Constant lateral noise, pixels (default 0.8).
    pub lateral_const_px: f64,
    /// Coefficient of `θ / (π/2 − θ)` in the lateral noise, pixels (default 0.035).
    pub lateral_angle_coeff_px: f64,
    /// Incidence angle beyond which a pixel gives no return, radians (default 78° = 1.361).
    pub max_incidence_angle_rad: f64,
}

impl Default for NoiseParams {
    fn default() -> Self {
        NoiseParams {
            axial_const_m: 0.0012,
            axial_quadratic_per_m: 0.0019,
            axial_min_depth_m: 0.4,
            axial_angle_coeff: 0.0001,
            lateral_const_px: 0.8,
            lateral_angle_coeff_px: 0.035,
            max_incidence_angle_rad: 78.0_f64.to_radians(),
        }
    }
}

impl NoiseParams {
    /// Axial standard deviation `σ_z(z, θ)`, metres, at depth `z_m` and incidence `theta_rad`.
    pub fn axial_sigma_m(&self, z_m: f64, theta_rad: f64) -> f64 {
        let g = theta_rad / (FRAC_PI_2 - theta_rad);
        self.axial_const_m
            + self.axial_quadratic_per_m * (z_m - self.axial_min_depth_m).powi(2)
            + self.axial_angle_coeff / z_m.sqrt() * g * g
    }

    /// Lateral standard deviation `σ_L(θ)`, pixels.
    pub fn lateral_sigma_px(&self, theta_rad: f64) -> f64 {
        self.lateral_const_px + self.lateral_angle_coeff_px * theta_rad / (FRAC_PI_2 - theta_rad)
    }

    /// Checks every coefficient is finite and ≥ 0 and the dropout angle in (0, 90°).
    pub fn validate(&self) -> Result<(), SensorError> {
        for (field, value) in [
            ("axial_const_m", self.axial_const_m),
            ("axial_quadratic_per_m", self.axial_quadratic_per_m),
            ("axial_min_depth_m", self.axial_min_depth_m),
            ("axial_angle_coeff", self.axial_angle_coeff),
            ("lateral_const_px", self.lateral_const_px),
            ("lateral_angle_coeff_px", self.lateral_angle_coeff_px),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SensorError::InvalidNoise {
                    field,
                    value,
                    reason: "must be finite and >= 0",
                });
            }
        }
        let a = self.max_incidence_angle_rad;
        if !(a > 0.0 && a < FRAC_PI_2) {
            return Err(SensorError::InvalidNoise {
                field: "max_incidence_angle_rad",
                value: a,
                reason: "must be in (0, pi/2)",
            });
        }
        Ok(())
    }
}

/// Which depth noise a render applies.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum NoiseModel {
    /// An ideal sensor: exact depths, no grazing dropout; only the depth range limits returns.
    #[default]
    None,
    /// The structured-light model of [`NoiseParams`] (Nguyen et al. 2012).
    Default(NoiseParams),
}

impl NoiseModel {
    /// The default structured-light noise, `NoiseModel::Default(NoiseParams::default())`.
    pub fn kinect() -> Self {
        NoiseModel::Default(NoiseParams::default())
    }
}

/// The SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mixer, the hash
/// of every counter-based seed in the crate (pixels here, trials in the experiment runner).
#[inline]
pub(crate) fn splitmix64_finalize(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A counter-based generator of the random numbers of one pixel: the `k`-th 64-bit word of
/// pixel `i` is a hash of `(seed, i, k)`, so a pixel's noise does not depend on which thread
/// renders it or in what order.
///
/// Written by hand: a `ChaCha8Rng` per pixel (`seed_from_u64` + `set_stream(i)`) gives the same
/// guarantee, but refills a 256-byte block per pixel, which costs more than the ray cast.
/// Normal deviates are rand_distr's ziggurat [`StandardNormal`] drawn from this stream.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PixelRng {
    key: u64,
    counter: u64,
}

impl PixelRng {
    /// The generator of pixel `pixel` under `seed`.
    pub(crate) fn new(seed: u64, pixel: u64) -> Self {
        PixelRng {
            key: splitmix64_finalize(
                splitmix64_finalize(seed ^ 0x5851_f42d_4c95_7f2d).wrapping_add(pixel),
            ),
            counter: 0,
        }
    }

    /// One standard normal number (ziggurat; usually one word of the stream).
    pub(crate) fn normal(&mut self) -> f64 {
        StandardNormal.sample(self)
    }
}

impl RngCore for PixelRng {
    fn next_u64(&mut self) -> u64 {
        self.counter += 1;
        splitmix64_finalize(
            self.key
                .wrapping_add(self.counter.wrapping_mul(0x9e37_79b9_7f4a_7c15)),
        )
    }

    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    fn fill_bytes(&mut self, dst: &mut [u8]) {
        rand::rand_core::impls::fill_bytes_via_next(self, dst)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn sigma_matches_published_constants() {
        let p = NoiseParams::default();
        // Nguyen et al. 2012: 1.2 mm at 0.4 m, 0.0012 + 0.0019 * 0.36 at 1 m.
        assert_relative_eq!(p.axial_sigma_m(0.4, 0.0), 0.0012, epsilon = 1e-12);
        assert_relative_eq!(p.axial_sigma_m(1.0, 0.0), 0.001884, epsilon = 1e-12);
        assert_relative_eq!(p.lateral_sigma_px(0.0), 0.8, epsilon = 1e-12);
        assert!(p.axial_sigma_m(1.0, 1.3) > p.axial_sigma_m(1.0, 0.5));
        p.validate().unwrap();
        let bad = NoiseParams {
            max_incidence_angle_rad: 2.0,
            ..p
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn pixel_rng_is_standard_normal_and_keyed() {
        let n = 200_000;
        let (mut s, mut s2, mut s4) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let mut rng = PixelRng::new(7, i);
            for _ in 0..3 {
                let a = rng.normal();
                s += a;
                s2 += a * a;
                s4 += a.powi(4);
            }
        }
        let m = s / (3 * n) as f64;
        let var = s2 / (3 * n) as f64 - m * m;
        let kurtosis = s4 / (3 * n) as f64;
        assert!(m.abs() < 0.01, "mean {m}");
        assert!((var - 1.0).abs() < 0.01, "var {var}");
        assert!((kurtosis - 3.0).abs() < 0.05, "E[x^4] {kurtosis}");
        // Pinned stream (rendered clouds and results/ depend on it): the first word of pixel
        // 3 under seed 7, computed apart from this code.
        assert_eq!(PixelRng::new(7, 3).next_u64(), 0x46d1_2616_a77e_4bb0);
        // The finaliser of the published SplitMix64 stream seeded with 0.
        assert_eq!(
            splitmix64_finalize(0x9e37_79b9_7f4a_7c15),
            0xe220_a839_7b1d_cdaf
        );
        let first = |seed, pixel| PixelRng::new(seed, pixel).normal();
        assert_ne!(first(7, 3), first(8, 3));
        assert_ne!(first(7, 3), first(7, 4));
        // Successive draws of one pixel are uncorrelated.
        let mut c = 0.0;
        for i in 0..n {
            let mut rng = PixelRng::new(11, i);
            c += rng.normal() * rng.normal();
        }
        assert!((c / n as f64).abs() < 0.01, "correlation {}", c / n as f64);
    }
}
