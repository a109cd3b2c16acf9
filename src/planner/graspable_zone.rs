//! Paper step 5, eq. (4): scanlines y = y_min + nΔy parallel to the object
//! frame's X axis, their leftmost and rightmost crossings with the concave
//! hull contour, and the graspable zone (right − left ≤ gripper range).
//!
//! Only scanlines that meet the contour are stored (sorted by n): a scanline
//! in a gap between two hull loops meets nothing and cannot be grasped. Every
//! hull edge spans at most 2·alpha (it is a chord of a triangle's
//! circumcircle), so the work and memory are bounded by the number of edges
//! times (2·alpha/Δy + 1), whatever the object's extent; a guard refuses
//! the scan when that bound is exceeded anyway (user-chosen huge alpha).
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::concave_hull::Xy;

/// One scanline of eq. (4) that meets the contour, object frame, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Scanline {
    /// n in y = y_min + nΔy.
    pub n: i64,
    /// Its y, metres.
    pub y: f64,
    /// Every crossing x with the contour, sorted ascending, metres.
    pub crossings: Vec<f64>,
    /// Leftmost crossing x, metres.
    pub left: f64,
    /// Rightmost crossing x, metres.
    pub right: f64,
    /// right − left ≤ gripper range (step 5).
    pub graspable: bool,
}

/// The scan of step 5.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GraspableZone {
    /// Lowest y of the contour, metres (eq. 4's y_min).
    pub y_min: f64,
    /// Highest y of the contour, metres.
    pub y_max: f64,
    /// Δy, metres.
    pub step: f64,
    /// Scanlines that meet the contour, ascending n.
    pub scanlines: Vec<Scanline>,
}

impl GraspableZone {
    /// Number of graspable scanlines.
    pub fn num_graspable(&self) -> usize {
        self.scanlines.iter().filter(|s| s.graspable).count()
    }

    /// Eq. (4)'s n of the scanline nearest y, `((y − y_min) / Δy).round()` (NaN or ±∞
    /// when that is not finite), bit for bit.
    ///
    /// Without the call to libm's `round` that `f64::round` is on x86-64's baseline (no
    /// SSE4.1 `roundsd`); ContactSums::new asks it for every point of every view. Below
    /// 2^52 the truncation through i64 is exact and so is the fraction it leaves, which
    /// settles the halfway case away from zero, as `round` does; from 2^52 on every value
    /// is an integer already.
    #[inline]
    pub fn nearest_n(&self, y: f64) -> f64 {
        let v = (y - self.y_min) / self.step;
        if !(v.abs() < 4_503_599_627_370_496.0) {
            return v; // 2^52 or beyond, ±∞ or NaN: `round` returns it as it is
        }
        let t = v as i64;
        let fraction = v - t as f64;
        let n = t + i64::from(fraction >= 0.5) - i64::from(fraction <= -0.5);
        (n as f64).copysign(v) // −0.4 rounds to −0, as with `round`
    }

    /// Index into `scanlines` of the scanline whose n is nearest to y
    /// (None when that n has no crossing).
    pub fn slot_of_y(&self, y: f64) -> Option<usize> {
        let n = self.nearest_n(y);
        if !n.is_finite() {
            return None;
        }
        let n = n as i64;
        self.scanlines.binary_search_by_key(&n, |s| s.n).ok()
    }
}

/// The scan would need more crossings than the guard allows.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanTooLarge {
    /// Crossings the contour would produce.
    pub crossings: f64,
    /// The guard.
    pub limit: f64,
}

/// Step 5 on the contour `edges` with step `step_m` and gripper range
/// `range_m`. Returns an empty zone for no edges.
pub fn scan(edges: &[[Xy; 2]], step_m: f64, range_m: f64) -> Result<GraspableZone, ScanTooLarge> {
    let (mut y_min, mut y_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for [a, b] in edges {
        y_min = y_min.min(a[1]).min(b[1]);
        y_max = y_max.max(a[1]).max(b[1]);
    }
    let mut zone = GraspableZone {
        y_min,
        y_max,
        step: step_m,
        scanlines: Vec::new(),
    };
    if edges.is_empty() {
        return Ok(zone);
    }
    let span = |lo: f64, hi: f64| {
        let n0 = ((lo - y_min) / step_m).ceil();
        let n1 = ((hi - y_min) / step_m).floor();
        (n0, n1)
    };
    // Guard: count before allocating.
    let mut total = 0.0f64;
    for [a, b] in edges {
        let (n0, n1) = span(a[1].min(b[1]), a[1].max(b[1]));
        total += (n1 - n0 + 1.0).max(0.0) + 1.0;
    }
    let limit = 64.0 * edges.len() as f64 + 1.0e6;
    if !(total <= limit) {
        return Err(ScanTooLarge {
            crossings: total,
            limit,
        });
    }
    let mut hits: Vec<(i64, f64)> = Vec::with_capacity(total as usize);
    for [a, b] in edges {
        let (lo, hi) = if a[1] <= b[1] { (a, b) } else { (b, a) };
        let (n0, n1) = span(lo[1], hi[1]);
        let (n0, n1) = (n0 as i64, n1 as i64);
        for n in n0..=n1 {
            let y = y_min + n as f64 * step_m; // eq. (4)
            if hi[1] == lo[1] {
                hits.push((n, lo[0]));
                hits.push((n, hi[0]));
            } else {
                let t = ((y - lo[1]) / (hi[1] - lo[1])).clamp(0.0, 1.0);
                hits.push((n, lo[0] + t * (hi[0] - lo[0])));
            }
        }
    }
    hits.sort_unstable_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let mut i = 0;
    while i < hits.len() {
        let n = hits[i].0;
        let mut j = i;
        while j < hits.len() && hits[j].0 == n {
            j += 1;
        }
        let crossings: Vec<f64> = hits[i..j].iter().map(|h| h.1).collect();
        let left = crossings[0];
        let right = crossings[crossings.len() - 1];
        zone.scanlines.push(Scanline {
            n,
            y: y_min + n as f64 * step_m,
            crossings,
            left,
            right,
            graspable: right - left <= range_m,
        });
        i = j;
    }
    Ok(zone)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 40 mm wide, 100 mm tall rectangle contour.
    fn rectangle(w: f64, h: f64) -> Vec<[Xy; 2]> {
        let c = [[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]];
        (0..4).map(|i| [c[i], c[(i + 1) % 4]]).collect()
    }

    #[test]
    fn nearest_n_is_round_bit_for_bit() {
        let zone = GraspableZone {
            y_min: 0.0,
            y_max: 0.0,
            step: 1.0,
            scanlines: Vec::new(),
        };
        let halfway_below = 0.5f64.next_down();
        let mut values = vec![
            0.0,
            -0.0,
            0.4,
            -0.4,
            0.5,
            -0.5,
            halfway_below,
            -halfway_below,
            1.5,
            -2.5,
            2.5f64.next_down(),
            4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            -9.1e18,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
        ];
        values.extend((0..2000).map(|i| (i as f64 - 1000.0) * 0.0137));
        for v in values {
            assert_eq!(zone.nearest_n(v).to_bits(), v.round().to_bits(), "{v}");
        }
        assert!(zone.nearest_n(f64::NAN).is_nan());
    }

    #[test]
    fn rectangle_scan() {
        let zone = scan(&rectangle(0.04, 0.1), 0.005, 0.085).expect("small");
        assert_eq!(zone.scanlines.len(), 21);
        for s in &zone.scanlines {
            assert!((s.left - 0.0).abs() < 1e-12 && (s.right - 0.04).abs() < 1e-12);
            assert!(s.graspable);
        }
        assert!((zone.scanlines[20].y - 0.1).abs() < 1e-12);
        let narrow = scan(&rectangle(0.04, 0.1), 0.005, 0.03).expect("small");
        assert_eq!(narrow.num_graspable(), 0);
    }

    #[test]
    fn a_triangle_is_graspable_above_a_height() {
        // Apex up: width at y is 0.1·(1 − y/0.1); graspable where ≤ 0.05 → y ≥ 0.05.
        let t = [[-0.05, 0.0], [0.05, 0.0], [0.0, 0.1]];
        let edges: Vec<[Xy; 2]> = (0..3).map(|i| [t[i], t[(i + 1) % 3]]).collect();
        let zone = scan(&edges, 0.01, 0.05 + 1e-12).expect("small");
        let first = zone.scanlines.iter().find(|s| s.graspable).expect("one");
        assert!((first.y - 0.05).abs() < 1e-12);
        assert_eq!(zone.slot_of_y(0.049), Some(5));
    }

    #[test]
    fn guard_refuses_absurd_scans() {
        assert!(scan(&rectangle(1.0, 1e9), 0.005, 0.085).is_err());
    }
}
