//! The two statistics the experiment reports: the Wilson score interval of a success rate
//! and Spearman's rank correlation with its two-sided p-value.
//!
//! The interval and the ranks are a few lines of a textbook formula, written here; the
//! Student t tail of the p-value is `statrs`' [`StudentsT`] (without its nalgebra feature).
//! All are checked against hand-computed and tabulated values below.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// The two-sided 95 % normal quantile z = Φ⁻¹(0.975).
pub const Z_95: f64 = 1.959_963_984_540_054;

/// Wilson score interval (Wilson 1927) of a binomial proportion: `successes` out of
/// `trials`, at normal quantile `z` (use [`Z_95`] for 95 %). Returns `(low, high)`, both in
/// [0, 1], or `None` when `trials == 0` or `successes > trials`.
///
/// With p̂ = k/n: centre = (p̂ + z²/2n) / (1 + z²/n),
/// half-width = z √(p̂(1−p̂)/n + z²/4n²) / (1 + z²/n).
pub fn wilson_interval(successes: usize, trials: usize, z: f64) -> Option<(f64, f64)> {
    if trials == 0 || successes > trials {
        return None;
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

/// Ranks 1..=n of `values`, ties given the average of the ranks they span (the "fractional"
/// ranking Spearman's ρ needs). NaN sorts last (callers pass finite values).
pub fn average_ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    let mut ranks = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && values[order[j]] == values[order[i]] {
            j += 1;
        }
        // Positions i..j (0-based) hold ranks i+1..=j; their mean is (i + 1 + j) / 2.
        let rank = (i + 1 + j) as f64 / 2.0;
        for &k in &order[i..j] {
            ranks[k] = rank;
        }
        i = j;
    }
    ranks
}

/// Spearman's rank correlation of paired samples.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Spearman {
    /// Number of pairs.
    pub n: usize,
    /// ρ in [−1, 1]: Pearson's correlation of the tie-averaged ranks; `None` when n < 3 or
    /// one sample is constant (ρ undefined).
    pub rho: Option<f64>,
    /// Two-sided p-value of ρ = 0 by the t approximation t = ρ √((n−2)/(1−ρ²)) with n − 2
    /// degrees of freedom (what scipy's `spearmanr` reports); `None` with `rho`.
    pub p_value: Option<f64>,
}

/// Spearman's ρ of `x` and `y` (same length; pairs with a non-finite value are dropped
/// first), with tie-aware average ranks ([`average_ranks`]) and the p-value of [`Spearman`].
pub fn spearman(x: &[f64], y: &[f64]) -> Spearman {
    let (xs, ys): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .unzip();
    let n = xs.len();
    let none = Spearman {
        n,
        rho: None,
        p_value: None,
    };
    if n < 3 {
        return none;
    }
    let (rx, ry) = (average_ranks(&xs), average_ranks(&ys));
    let mean = (n as f64 + 1.0) / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        let (dx, dy) = (a - mean, b - mean);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx == 0.0 || syy == 0.0 {
        return none;
    }
    let rho = (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0);
    let df = (n - 2) as f64;
    let p_value = if rho.abs() >= 1.0 {
        // A perfect ρ: t is infinite, p = 0 (as scipy).
        0.0
    } else {
        let t = rho * (df / (1.0 - rho * rho)).sqrt();
        student_t_two_sided_p(t, df)
    };
    Spearman {
        n,
        rho: Some(rho),
        p_value: Some(p_value),
    }
}

/// Two-sided p-value P(|T| ≥ |t|) = 2 P(T ≥ |t|) of Student's t with `df` > 0 degrees of
/// freedom (the upper tail from `statrs`' [`StudentsT::sf`], accurate for small p).
pub fn student_t_two_sided_p(t: f64, df: f64) -> f64 {
    if !t.is_finite() {
        return 0.0;
    }
    let dist = StudentsT::new(0.0, 1.0, df).expect("df > 0: n ≥ 3 pairs give df ≥ 1");
    (2.0 * dist.sf(t.abs())).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn wilson_of_8_of_10_by_hand() {
        // p̂ = 0.8, z² = 3.841459, 1 + z²/n = 1.3841459;
        // centre = (0.8 + 0.1920730) / 1.3841459 = 0.7167402;
        // half = 1.959964 · √(0.016 + 0.0096036) / 1.3841459 = 0.2265777.
        let (lo, hi) = wilson_interval(8, 10, Z_95).expect("n > 0");
        assert_abs_diff_eq!(lo, 0.7167402 - 0.2265777, epsilon = 1e-6);
        assert_abs_diff_eq!(hi, 0.7167402 + 0.2265777, epsilon = 1e-6);
    }

    #[test]
    fn wilson_edges() {
        // 0 of 10: low = 0, high = z²/n / (1 + z²/n) = 0.3841459 / 1.3841459 = 0.2775328.
        let (lo, hi) = wilson_interval(0, 10, Z_95).expect("n > 0");
        assert_abs_diff_eq!(lo, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(hi, 0.2775328, epsilon = 1e-6);
        // 10 of 10 mirrors it.
        let (lo, hi) = wilson_interval(10, 10, Z_95).expect("n > 0");
        assert_abs_diff_eq!(lo, 1.0 - 0.2775328, epsilon = 1e-6);
        assert_abs_diff_eq!(hi, 1.0, epsilon = 1e-12);
        assert_eq!(wilson_interval(0, 0, Z_95), None);
        assert_eq!(wilson_interval(3, 2, Z_95), None);
    }

    #[test]
    fn ranks_average_ties() {
        assert_eq!(
            average_ranks(&[5.0, 6.0, 7.0, 8.0, 7.0]),
            vec![1.0, 2.0, 3.5, 5.0, 3.5]
        );
        assert_eq!(average_ranks(&[2.0, 2.0, 2.0]), vec![2.0, 2.0, 2.0]);
        assert_eq!(average_ranks(&[3.0, 1.0, 2.0]), vec![3.0, 1.0, 2.0]);
        assert!(average_ranks(&[]).is_empty());
    }

    #[test]
    fn spearman_with_ties_by_hand() {
        // Ranks x = 1..5, y = [1, 2, 3.5, 5, 3.5]; deviations from 3: dx = [−2, −1, 0, 1, 2],
        // dy = [−2, −1, 0.5, 2, 0.5]; Σ dx dy = 8, Σ dx² = 10, Σ dy² = 9.5: ρ = 8/√95.
        let s = spearman(&[1.0, 2.0, 3.0, 4.0, 5.0], &[5.0, 6.0, 7.0, 8.0, 7.0]);
        assert_eq!(s.n, 5);
        let rho = s.rho.expect("defined");
        assert_abs_diff_eq!(rho, 8.0 / 95f64.sqrt(), epsilon = 1e-12);
        // t = ρ √(3 / (1 − ρ²)) = 2.48868, df 3: p = 0.0886 (scipy.stats.spearmanr: 0.08858700).
        assert_abs_diff_eq!(s.p_value.expect("defined"), 0.088587, epsilon = 1e-5);
    }

    #[test]
    fn spearman_monotone_and_degenerate() {
        let x = [0.1, 0.4, 0.2, 0.9, 0.5];
        let y: Vec<f64> = x.iter().map(|v: &f64| v.powi(3)).collect();
        assert_eq!(spearman(&x, &y).rho, Some(1.0));
        let neg: Vec<f64> = x.iter().map(|v| -v).collect();
        assert_eq!(spearman(&x, &neg).rho, Some(-1.0));
        assert_eq!(spearman(&x, &neg).p_value, Some(0.0));
        // Constant sample, too few pairs, NaN pairs dropped.
        assert_eq!(spearman(&x, &[1.0; 5]).rho, None);
        assert_eq!(spearman(&[1.0, 2.0], &[2.0, 1.0]).rho, None);
        let s = spearman(&[1.0, f64::NAN, 2.0, 3.0], &[1.0, 5.0, 2.0, 3.0]);
        assert_eq!((s.n, s.rho), (3, Some(1.0)));
    }

    #[test]
    fn student_t_matches_tables() {
        // Two-sided 5 % critical values: df 10 → 2.228139, df 3 → 3.182446, df 1 → 12.7062.
        assert_abs_diff_eq!(student_t_two_sided_p(2.228139, 10.0), 0.05, epsilon = 1e-6);
        assert_abs_diff_eq!(student_t_two_sided_p(3.182446, 3.0), 0.05, epsilon = 1e-6);
        assert_abs_diff_eq!(student_t_two_sided_p(-12.7062, 1.0), 0.05, epsilon = 1e-5);
        // t = 0 gives p = 1; df 1 is Cauchy: P(|T| ≥ 1) = 0.5.
        assert_abs_diff_eq!(student_t_two_sided_p(0.0, 7.0), 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(student_t_two_sided_p(1.0, 1.0), 0.5, epsilon = 1e-9);
    }
}
