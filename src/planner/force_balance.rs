//! Paper steps 6 and 7: force balance of a grasp candidate on the XOY plane
//! (eq. 5, the angle between the two fitted side lines) and on the XOZ plane
//! (eq. 9–10, the mean-Z difference ΔZ of the left and right contact regions).
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::geom::Point3;

use super::graspable_zone::GraspableZone;

/// A side line x = k·y + b in the object frame's XOY plane (metres).
///
/// Deviation from paper: eq. (5) fits y = kx + b. The two sides of a grasp
/// run along the principal axis Y, i.e. nearly vertical in XOY, where
/// y = kx + b has a near-zero denominator (Σx² − (Σx)²/n → 0) and k → ∞. We fit x as
/// a function of y with the same least-squares formulas, roles swapped, which
/// is well conditioned exactly there: k is the line's tilt away from Y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideLine {
    /// dx/dy, unitless.
    pub k: f64,
    /// x at y = 0, metres.
    pub b: f64,
}

impl SideLine {
    /// x on the line at height y, metres.
    pub fn x_at(&self, y: f64) -> f64 {
        self.k * y + self.b
    }
}

/// Eq. (5) with x and y swapped: least-squares x = k·y + b through
/// (y_i, x_i). `None` with fewer than two distinct y (no line).
pub fn fit_x_of_y(ys: &[f64], xs: &[f64]) -> Option<SideLine> {
    let n = ys.len().min(xs.len());
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let my = ys[..n].iter().sum::<f64>() / nf;
    let mx = xs[..n].iter().sum::<f64>() / nf;
    // Centred sums: Σ(x−x̄)(y−ȳ) = Σxy − ΣxΣy/n, Σ(y−ȳ)² = Σy² − (Σy)²/n.
    let (mut sxy, mut syy) = (0.0, 0.0);
    for i in 0..n {
        let (dy, dx) = (ys[i] - my, xs[i] - mx);
        sxy += dx * dy;
        syy += dy * dy;
    }
    if !(syy > 0.0) {
        return None;
    }
    let k = sxy / syy; // eq. (5), k
    let b = mx - k * my; // eq. (5), b
    Some(SideLine { k, b })
}

/// Step 6: the XOY force-balance figure, the angle between two side lines,
/// |atan k_left − atan k_right|, radians in [0, π).
pub fn xoy_angle(left: &SideLine, right: &SideLine) -> f64 {
    (left.k.atan() - right.k.atan()).abs()
}

/// Eq. (10): ΔZ = |mean z_left − mean z_right|, metres.
pub fn delta_z(mean_z_left: f64, mean_z_right: f64) -> f64 {
    (mean_z_left - mean_z_right).abs()
}

/// Per-scanline sums of the contact regions (eq. 9): for every scanline slot
/// of `zone`, the count and Σz of the object-frame points whose nearest
/// scanline is that one and whose x lies within `band_m` of its leftmost
/// (resp. rightmost) crossing.
///
/// Deviation from paper: eq. (9) takes the points whose x lies between two
/// adjacent red (side) points; our contour crossings are exact, so we take a
/// band of ± `band_m` around each crossing instead, which is the strip the
/// finger pad touches. The two bands are exclusive: a point within both
/// (a section narrower than 2 · `band_m`, a stem or a thin handle) goes to
/// the nearer crossing, and one exactly midway to neither. Overlapping
/// bands would put the same points in both means and drive ΔZ to 0 on every
/// narrow section, whatever its real depth difference.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactSums {
    /// Left contact points per slot.
    pub num_left: Vec<usize>,
    /// Σz of the left contact points per slot, metres.
    pub sum_z_left: Vec<f64>,
    /// Right contact points per slot.
    pub num_right: Vec<usize>,
    /// Σz of the right contact points per slot, metres.
    pub sum_z_right: Vec<f64>,
}

impl ContactSums {
    /// No contact point yet on any of `m` scanline slots.
    pub fn empty(m: usize) -> ContactSums {
        ContactSums {
            num_left: vec![0; m],
            sum_z_left: vec![0.0; m],
            num_right: vec![0; m],
            sum_z_right: vec![0.0; m],
        }
    }

    /// Accumulate the contact regions of every graspable scanline.
    pub fn new(zone: &GraspableZone, points_in_object: &[Point3], band_m: f64) -> ContactSums {
        let m = zone.scanlines.len();
        let mut s = ContactSums::empty(m);
        // Dense n → slot table (scanlines are nearly always contiguous in n);
        // its size is bounded by the number of scanlines, else fall back to
        // a binary search.
        let (n0, n1) = match (zone.scanlines.first(), zone.scanlines.last()) {
            (Some(a), Some(b)) => (a.n, b.n),
            _ => return s,
        };
        // Only points of graspable scanlines count. With Δy > 0 `nearest_n` is monotonic in
        // y, so a point at or below a y whose n lies below the lowest graspable n (or at or
        // above one whose n lies above the highest) is in no graspable slot: two comparisons
        // skip it (most of a too-wide object's points, whose graspable lines are a tip's
        // few). Bounds one scanline outside, checked through `nearest_n` itself (else none).
        let mut graspable_n = zone.scanlines.iter().filter(|l| l.graspable).map(|l| l.n);
        let Some(first) = graspable_n.next() else {
            return s;
        };
        let (g0, g1) = graspable_n.fold((first, first), |(a, b), n| (a.min(n), b.max(n)));
        let at_n = |n: i64| zone.y_min + n as f64 * zone.step;
        let monotonic = zone.step > 0.0;
        let y_below = Some(at_n(g0 - 1))
            .filter(|&y| monotonic && zone.nearest_n(y) < g0 as f64)
            .unwrap_or(f64::NEG_INFINITY);
        let y_above = Some(at_n(g1 + 1))
            .filter(|&y| monotonic && zone.nearest_n(y) > g1 as f64)
            .unwrap_or(f64::INFINITY);
        let dense: Option<Vec<u32>> = (n1 - n0 < 4 * m as i64 + 1024).then(|| {
            let mut table = vec![u32::MAX; (n1 - n0 + 1) as usize];
            for (slot, line) in zone.scanlines.iter().enumerate() {
                table[(line.n - n0) as usize] = slot as u32;
            }
            table
        });
        for p in points_in_object {
            if p.y <= y_below || p.y >= y_above {
                continue;
            }
            let slot = match &dense {
                Some(table) => {
                    let n = zone.nearest_n(p.y);
                    let i = n - n0 as f64;
                    if !(i >= 0.0 && i < table.len() as f64) {
                        continue;
                    }
                    // 0 ≤ i < len: through i64 a single conversion, where f64 → usize
                    // is branchy; the same index.
                    match table[i as i64 as usize] {
                        u32::MAX => continue,
                        slot => slot as usize,
                    }
                }
                None => match zone.slot_of_y(p.y) {
                    Some(slot) => slot,
                    None => continue,
                },
            };
            let line = &zone.scanlines[slot];
            if !line.graspable {
                continue;
            }
            let (to_left, to_right) = ((p.x - line.left).abs(), (p.x - line.right).abs());
            if to_left <= band_m && to_left < to_right {
                s.num_left[slot] += 1;
                s.sum_z_left[slot] += p.z;
            } else if to_right <= band_m && to_right < to_left {
                s.num_right[slot] += 1;
                s.sum_z_right[slot] += p.z;
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::graspable_zone::Scanline;

    #[test]
    fn exact_lines_give_their_exact_angle() {
        let ys: Vec<f64> = (0..5).map(|i| i as f64 * 0.005).collect();
        // Vertical parallel sides: k = 0 both, angle 0 (y = kx + b would divide by 0).
        let l = fit_x_of_y(&ys, &[0.0; 5]).expect("line");
        let r = fit_x_of_y(&ys, &[0.05; 5]).expect("line");
        assert_eq!((l.k, l.b, r.b), (0.0, 0.0, 0.05));
        assert_eq!(xoy_angle(&l, &r), 0.0);
        // Tilted parallel sides: angle 0 again.
        let xl: Vec<f64> = ys.iter().map(|y| 0.3 * y - 0.01).collect();
        let xr: Vec<f64> = ys.iter().map(|y| 0.3 * y + 0.04).collect();
        let (l, r) = (fit_x_of_y(&ys, &xl).unwrap(), fit_x_of_y(&ys, &xr).unwrap());
        assert!((l.k - 0.3).abs() < 1e-12 && (l.b + 0.01).abs() < 1e-12);
        assert!(xoy_angle(&l, &r) < 1e-12);
        // Sides tilted ±10° from Y (a cone): angle exactly 20°.
        let t = 10f64.to_radians().tan();
        let xl: Vec<f64> = ys.iter().map(|y| t * y).collect();
        let xr: Vec<f64> = ys.iter().map(|y| 0.05 - t * y).collect();
        let (l, r) = (fit_x_of_y(&ys, &xl).unwrap(), fit_x_of_y(&ys, &xr).unwrap());
        assert!((xoy_angle(&l, &r) - 20f64.to_radians()).abs() < 1e-12);
        // No line through one height.
        assert_eq!(fit_x_of_y(&[0.1, 0.1], &[0.0, 1.0]), None);
    }

    /// A zone of one graspable scanline at y = 0 from x = 0 to x = `width`.
    fn one_scanline(width: f64) -> GraspableZone {
        GraspableZone {
            y_min: 0.0,
            y_max: 0.0,
            step: 0.005,
            scanlines: vec![Scanline {
                n: 0,
                y: 0.0,
                crossings: vec![0.0, width],
                left: 0.0,
                right: width,
                graspable: true,
            }],
        }
    }

    #[test]
    fn delta_z_on_a_constructed_case() {
        // One scanline, left side at x = 0, right side at x = 0.05; left
        // contact points at depths 0.010 and 0.012, right at 0.020; a point in
        // the middle (x = 0.025) is in neither region.
        let zone = one_scanline(0.05);
        let pts = [
            Point3::new(0.001, 0.001, 0.010),
            Point3::new(-0.002, -0.002, 0.012),
            Point3::new(0.025, 0.0, 0.5),
            Point3::new(0.049, 0.002, 0.020),
        ];
        let s = ContactSums::new(&zone, &pts, 0.004);
        assert_eq!((s.num_left[0], s.num_right[0]), (2, 1));
        let dz = delta_z(s.sum_z_left[0] / 2.0, s.sum_z_right[0]);
        assert!((dz - 0.009).abs() < 1e-15);
    }

    #[test]
    fn only_graspable_scanlines_collect_points_at_their_edges_too() {
        // Scanlines n = 0..10 at 5 mm, graspable only n = 4 and 6: the points at and
        // around every scanline's half-way y (where the nearest n changes) land in the
        // slot `slot_of_y` gives, whichever side of the skipped range they are.
        let step = 0.005;
        let zone = GraspableZone {
            y_min: -0.02,
            y_max: 0.03,
            step,
            scanlines: (0..=10)
                .map(|n| Scanline {
                    n,
                    y: -0.02 + n as f64 * step,
                    crossings: vec![0.0, 0.05],
                    left: 0.0,
                    right: 0.05,
                    graspable: n == 4 || n == 6,
                })
                .collect(),
        };
        let mut pts = Vec::new();
        for k in -4..=46 {
            let y = -0.02 + k as f64 * 0.5 * step;
            for y in [y.next_down(), y, y.next_up()] {
                pts.push(Point3::new(0.001, y, 1.0));
                pts.push(Point3::new(0.049, y, 2.0));
            }
        }
        let s = ContactSums::new(&zone, &pts, 0.004);
        let mut want = ContactSums::empty(zone.scanlines.len());
        for p in &pts {
            if let Some(slot) = zone.slot_of_y(p.y).filter(|&i| zone.scanlines[i].graspable) {
                if p.x < 0.025 {
                    want.num_left[slot] += 1;
                    want.sum_z_left[slot] += p.z;
                } else {
                    want.num_right[slot] += 1;
                    want.sum_z_right[slot] += p.z;
                }
            }
        }
        assert_eq!(s, want);
        assert!(s.num_left[4] > 0 && s.num_left[6] > 0 && s.num_left[5] == 0);
    }

    /// A 6 mm stem whose face is slanted in depth: z rises 1 mm per mm of x,
    /// so the left half's points lie 3 mm shallower than the right half's.
    /// With the default 5 mm bands both overlap the whole stem; exclusive
    /// bands give each point to the nearer side, so ΔZ is the slant's 3.1 mm
    /// (left mean at x = 1.45 mm, right at 4.55 mm), not 0.
    #[test]
    fn stem_narrower_than_two_bands_keeps_its_delta_z() {
        let width = 0.006;
        let zone = one_scanline(width);
        // 61 points across, 0.1 mm apart; the middle one (x = 3 mm) is in neither band.
        let pts: Vec<Point3> = (0..=60)
            .map(|i| {
                let x = i as f64 * 1e-4;
                Point3::new(x, 0.0, 0.1 + x)
            })
            .collect();
        let s = ContactSums::new(&zone, &pts, 0.005);
        assert_eq!((s.num_left[0], s.num_right[0]), (30, 30));
        let dz = delta_z(
            s.sum_z_left[0] / s.num_left[0] as f64,
            s.sum_z_right[0] / s.num_right[0] as f64,
        );
        assert!((dz - 0.0031).abs() < 1e-9, "ΔZ = {dz}");
        // No point is counted on both sides.
        assert!(s.num_left[0] + s.num_right[0] <= pts.len());
    }
}
