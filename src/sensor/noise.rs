//! Depth noise of a structured-light sensor (Kinect / Xtion), seeded per pixel.

use std::f64::consts::FRAC_PI_2;

use super::SensorError;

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

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A counter-based generator of the random numbers of one pixel: the `k`-th number of pixel
/// `i` is a hash of `(seed, i, k)`, so a pixel's noise does not depend on which thread renders
/// it or in what order.
///
/// Written by hand: a `ChaCha8Rng` per pixel (`seed_from_u64` + `set_stream(i)`) gives the same
/// guarantee, but refills a 256-byte block per pixel, which costs more than the ray cast.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PixelRng {
    key: u64,
    counter: u64,
}

impl PixelRng {
    /// The generator of pixel `pixel` under `seed`.
    pub(crate) fn new(seed: u64, pixel: u64) -> Self {
        PixelRng {
            key: mix64(mix64(seed ^ 0x5851_f42d_4c95_7f2d).wrapping_add(pixel)),
            counter: 0,
        }
    }

    /// Uniform in (0, 1], 53 random bits.
    fn uniform_open0(&mut self) -> f64 {
        self.counter += 1;
        let x = mix64(
            self.key
                .wrapping_add(self.counter.wrapping_mul(0x9e37_79b9_7f4a_7c15)),
        );
        ((x >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Two independent standard normal numbers (Box–Muller).
    pub(crate) fn normal_pair(&mut self) -> (f64, f64) {
        let r = (-2.0 * self.uniform_open0().ln()).sqrt();
        let phi = std::f64::consts::TAU * self.uniform_open0();
        (r * phi.cos(), r * phi.sin())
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
        let (mut s, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let (a, b) = PixelRng::new(7, i).normal_pair();
            s += a + b;
            s2 += a * a + b * b;
        }
        let m = s / (2 * n) as f64;
        let var = s2 / (2 * n) as f64 - m * m;
        assert!(m.abs() < 0.01, "mean {m}");
        assert!((var - 1.0).abs() < 0.01, "var {var}");
        assert_eq!(
            PixelRng::new(7, 3).normal_pair(),
            PixelRng::new(7, 3).normal_pair()
        );
        assert_ne!(
            PixelRng::new(7, 3).normal_pair(),
            PixelRng::new(8, 3).normal_pair()
        );
        assert_ne!(
            PixelRng::new(7, 3).normal_pair(),
            PixelRng::new(7, 4).normal_pair()
        );
    }
}
