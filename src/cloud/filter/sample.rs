//! The plane search's points in [`FilterOrder::PlaneFirst`](super::FilterOrder): one
//! raw point in each of a fixed pseudo-random share of the occupied voxels, taken in
//! the range gate's pass.
//!
//! Why voxels, and a share of them, not every k-th point: a depth camera samples a near
//! surface more densely than a far one (a pixel covers 1.75 mm at 1 m, 3.5 mm at 2 m),
//! and the plane search's shares (`min_inlier_fraction`, the support test's far-side
//! share) are per voxel in the paper's order. Taking the voxels of that same grid
//! (same size, same anchor), each kept or not by a hash of its index, gives every
//! surface the share of the sample it has of the voxels, in expectation, grid effects
//! included (a noisy plane that straddles a voxel boundary fills two layers of either).
//! A coarser grid of its own would weigh such effects differently: with 1 cm cubes, a
//! wall on a cube boundary was counted twice, the table in front of it once, and the
//! wall found first (`the_object_on_the_view_axis_is_chosen_not_the_wall_or_its_neighbour`
//! with one plane). The sample's grid is centred on the world's lattice (the gate's box,
//! the voxel grid's anchor, is known only after the pass), so its boundaries are not the
//! voxel grid's: same size, same statistics.

use super::distance::{DistanceFilterParams, in_range};
use crate::geom::Point3;

/// An empty slot of [`CellTable`]: no packed key reaches it (63 bits at most).
const EMPTY: u64 = u64::MAX;

/// Bits per axis of a packed voxel key (the index modulo 2^21).
const AXIS_BITS: u32 = 21;
const AXIS_MASK: u64 = (1 << AXIS_BITS) - 1;

/// 1.5 · 2^52: added to a float below 2^51 in magnitude, it leaves the nearest integer
/// (ties to even) in the low bits of the sum's mantissa.
const ROUNDING: f64 = 6_755_399_441_055_744.0;

/// Tables of more slots than this (16 MB) are not kept for the next call.
const MAX_RETAINED_SLOTS: usize = 1 << 20;

/// Points scanned between two visits of the cell table (a 24 KB buffer of [`Chosen`]).
const CHUNK: usize = 1024;

/// A point of a chosen voxel, waiting in [`gate_bounds_and_sample`]'s buffer.
#[derive(Clone, Copy, Default)]
struct Chosen {
    key: u64,
    hash: u64,
    index: u32,
}

/// A cell of [`CellTable`]: its packed voxel key and its sample so far, as the top half
/// of the point's [`rank`] above its index in the input.
#[derive(Clone, Copy)]
struct Slot {
    key: u64,
    value: u64,
}

const EMPTY_SLOT: Slot = Slot {
    key: EMPTY,
    value: EMPTY,
};

thread_local! {
    /// The cell table's slots, kept between calls on this thread (no fresh pages per plan).
    static SLOTS: std::cell::Cell<Vec<Slot>> = const { std::cell::Cell::new(Vec::new()) };
}

/// The splitmix64 finaliser: a voxel key to 64 well-mixed bits, so that the kept voxels
/// form no pattern on a regular surface.
#[inline(always)]
fn mix(mut h: u64) -> u64 {
    h = (h ^ (h >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^ (h >> 31)
}

/// Which point of a voxel is its sample: the smallest rank, a hash of the coordinates'
/// bits, so the choice depends on the voxel's point set, not on the input order, and
/// falls anywhere in the voxel.
#[inline(always)]
fn rank(p: &Point3) -> u64 {
    mix(mix(mix(p.x.to_bits()) ^ p.y.to_bits()) ^ p.z.to_bits())
}

/// `a` before `b` as a voxel's sample: smaller [`rank`], then the total order of the
/// coordinates (x, y, z); false for equal points.
fn before(a: &Point3, b: &Point3) -> bool {
    rank(a).cmp(&rank(b)).then(
        a.x.total_cmp(&b.x)
            .then(a.y.total_cmp(&b.y))
            .then(a.z.total_cmp(&b.z)),
    ) == std::cmp::Ordering::Less
}

/// Open addressing (linear probing, load at most 1/2) from a voxel key to its sample.
struct CellTable {
    slots: Vec<Slot>,
    len: usize,
}

impl CellTable {
    fn new(mut slots: Vec<Slot>) -> CellTable {
        // 2^14 slots (256 KB) hold 8 192 voxels; more grow the table (and stay for the
        // next call).
        let len = slots.len().max(1 << 14);
        slots.clear();
        slots.resize(len, EMPTY_SLOT);
        CellTable { slots, len: 0 }
    }

    /// A voxel's first slot, from the low bits of its hash (the chosen voxels' top bits
    /// are all small: they are below the share's threshold).
    #[inline(always)]
    fn home(&self, hash: u64) -> usize {
        hash as usize & (self.slots.len() - 1)
    }

    /// Offers point `index` of `points` to the voxel `key` (with hash `hash`).
    fn offer(&mut self, key: u64, hash: u64, index: u32, points: &[Point3]) {
        let p = &points[index as usize];
        // The rank's top half, then the index: a plain minimum picks the smallest rank;
        // only equal top halves (about 1 in 2^32 pairs) need the full comparison.
        let value = (rank(p) >> 32) << 32 | u64::from(index);
        let mask = self.slots.len() - 1;
        let mut i = self.home(hash);
        loop {
            let slot = &mut self.slots[i];
            if slot.key == key {
                let current = slot.value;
                if (value ^ current) >> 32 == 0 {
                    if before(p, &points[(current & 0xFFFF_FFFF) as usize]) {
                        slot.value = value;
                    }
                } else {
                    slot.value = value.min(current);
                }
                return;
            }
            if slot.key == EMPTY {
                *slot = Slot { key, value };
                self.len += 1;
                if 2 * self.len > self.slots.len() {
                    self.grow();
                }
                return;
            }
            i = (i + 1) & mask;
        }
    }

    /// Doubles the table.
    fn grow(&mut self) {
        let doubled = vec![EMPTY_SLOT; 2 * self.slots.len()];
        let old = std::mem::replace(&mut self.slots, doubled);
        let mask = self.slots.len() - 1;
        for s in old.into_iter().filter(|s| s.key != EMPTY) {
            let mut i = self.home(mix(s.key));
            while self.slots[i].key != EMPTY {
                i = (i + 1) & mask;
            }
            self.slots[i] = s;
        }
    }
}

/// What [`scan_chunk`] found in its chunk.
struct ChunkScan {
    /// Points the range gate kept.
    count: usize,
    /// Their box (empty: +∞ to −∞).
    lo: [f64; 3],
    hi: [f64; 3],
    /// Kept points in chosen voxels, the first entries of the buffer.
    num_chosen: usize,
}

/// [`gate_bounds_and_sample`]'s pass over one chunk of at most [`CHUNK`] points, the
/// first of index `first`: the gate, the box, and the points of chosen voxels, written
/// to `chosen` for the cell table. Out of line and calling nothing, so that the box,
/// the count and the constants stay in registers.
#[inline(never)]
fn scan_chunk(
    chunk: &[Point3],
    first: usize,
    keep: impl Fn(&Point3) -> bool,
    inverse: f64,
    threshold: u64,
    chosen: &mut [Chosen; CHUNK],
) -> ChunkScan {
    let mut count = 0usize;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut num_chosen = 0;
    for (i, p) in chunk.iter().enumerate() {
        if !keep(p) {
            continue;
        }
        count += 1;
        let mut key = 0u64;
        for a in 0..3 {
            let v = p[a];
            // Kept points are finite: plain comparisons give the box.
            lo[a] = if v < lo[a] { v } else { lo[a] };
            hi[a] = if v > hi[a] { v } else { hi[a] };
            // The nearest integer to q, in the low bits of q + 1.5 · 2^52 (exact for
            // |q| < 2^51; beyond, some bits of it: no panic, and still a function of the
            // point), one add instead of a saturating float-to-integer conversion.
            let cell = (v * inverse + ROUNDING).to_bits();
            key = key << AXIS_BITS | (cell & AXIS_MASK);
        }
        let hash = mix(key);
        if hash < threshold {
            // num_chosen ≤ i < CHUNK.
            chosen[num_chosen] = Chosen {
                key,
                hash,
                index: (first + i) as u32,
            };
            num_chosen += 1;
        }
    }
    ChunkScan {
        count,
        lo,
        hi,
        num_chosen,
    }
}

/// The range gate ([`super::distance_filter`]) and the plane search's sample in one read
/// of `points`: the gate's count, the box of the points it keeps (`None` when none), and
/// the sample: of the voxels of edge `voxel_m` (centred on the world's lattice: voxel
/// `(i, j, k)` covers `[i − ½, i + ½) × [j − ½, j + ½) × [k − ½, k + ½) · voxel_m`, ties to
/// even) that hold kept points,
/// those whose mixed index falls below `share` of the hash range (a fixed pseudo-random
/// choice, `share` of the voxels in expectation), and of each one kept point, in
/// ascending packed voxel key.
///
/// The sample depends only on the set of input points, not on their order. `None` when
/// `voxel_m` is not positive and finite, or there are 2^32 points or more: the caller
/// runs the paper's order. Voxels 2^21 apart on an axis (4 km at 2 mm) share a key,
/// which only merges their samples.
///
/// Only the chosen voxels are stored, so a point of another voxel costs its index and
/// one hash (no table look-up, no memory written).
pub(crate) fn gate_bounds_and_sample(
    points: &[Point3],
    camera_in_world: &Point3,
    params: &DistanceFilterParams,
    voxel_m: f64,
    share: f64,
) -> Option<GateAndSample> {
    if !(voxel_m > 0.0 && voxel_m.is_finite()) || u32::try_from(points.len()).is_err() {
        return None;
    }
    let keep = in_range(camera_in_world, params);
    let inverse = 1.0 / voxel_m;
    // share × 2^64 (saturating; a NaN share keeps nothing).
    let threshold = (share.clamp(0.0, 1.0) * 18_446_744_073_709_551_616.0) as u64;
    let mut table = CellTable::new(SLOTS.take());
    let mut count = 0usize;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut chosen = [Chosen::default(); CHUNK];
    for (c, chunk) in points.chunks(CHUNK).enumerate() {
        let ChunkScan {
            count: n,
            lo: l,
            hi: h,
            num_chosen,
        } = scan_chunk(chunk, c * CHUNK, keep, inverse, threshold, &mut chosen);
        count += n;
        for a in 0..3 {
            // Finite or infinite, never NaN: plain comparisons.
            lo[a] = if l[a] < lo[a] { l[a] } else { lo[a] };
            hi[a] = if h[a] > hi[a] { h[a] } else { hi[a] };
        }
        for s in &chosen[..num_chosen] {
            table.offer(s.key, s.hash, s.index, points);
        }
    }
    let mut cells: Vec<(u64, u32)> = table
        .slots
        .iter()
        .filter(|s| s.key != EMPTY)
        .map(|s| (s.key, (s.value & 0xFFFF_FFFF) as u32))
        .collect();
    // Keys are unique: the order is the key order whatever the input's.
    cells.sort_unstable_by_key(|c| c.0);
    let sample = cells.iter().map(|&(_, i)| points[i as usize]).collect();
    if table.slots.len() <= MAX_RETAINED_SLOTS {
        SLOTS.set(table.slots);
    }
    Some(GateAndSample {
        num_in_range: count,
        bounds: (count > 0).then(|| (Point3::from(lo), Point3::from(hi))),
        sample,
    })
}

/// What [`gate_bounds_and_sample`] returns.
pub(crate) struct GateAndSample {
    /// Points the range gate kept.
    pub num_in_range: usize,
    /// Their bounding box, `None` when none.
    pub bounds: Option<(Point3, Point3)>,
    /// The plane search's points.
    pub sample: Vec<Point3>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::seq::SliceRandom;

    fn all() -> DistanceFilterParams {
        DistanceFilterParams {
            min_range_m: 0.0,
            max_range_m: f64::INFINITY,
        }
    }

    fn sample_of(points: &[Point3], voxel_m: f64, share: f64) -> Vec<Point3> {
        gate_bounds_and_sample(points, &Point3::origin(), &all(), voxel_m, share)
            .expect("a valid voxel")
            .sample
    }

    /// The voxel `(i, j, k)` of `p`, centred on the multiples of `voxel_m`.
    fn voxel_of(p: &Point3, voxel_m: f64) -> [i64; 3] {
        std::array::from_fn(|a| (p[a] / voxel_m).round_ties_even() as i64)
    }

    #[test]
    fn one_point_in_about_a_share_of_the_voxels_whatever_the_order() {
        // A 40 × 40 cm patch across the origin sampled every 1 mm: 200 × 200 voxels of 2 mm.
        let mut points: Vec<Point3> = (0..400)
            .flat_map(|i| (0..400).map(move |j| (i, j)))
            .map(|(i, j)| {
                // A quarter millimetre off the voxel boundaries (no rounding ties).
                let (x, y) = (i as f64 * 0.001, j as f64 * 0.001);
                Point3::new(-0.19975 + x, -0.19975 + y, 0.0005)
            })
            .collect();
        let mut voxels: Vec<[i64; 3]> = points.iter().map(|p| voxel_of(p, 0.002)).collect();
        voxels.sort_unstable();
        voxels.dedup();
        let sample = sample_of(&points, 0.002, 0.04);
        // 4 % of the voxels, within 4 binomial standard deviations.
        let expected = 0.04 * voxels.len() as f64;
        let sd = (expected * 0.96).sqrt();
        assert!(
            (sample.len() as f64 - expected).abs() < 4.0 * sd,
            "{} of {}",
            sample.len(),
            voxels.len()
        );
        let mut seen: Vec<[i64; 3]> = sample.iter().map(|p| voxel_of(p, 0.002)).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), sample.len(), "one point per voxel");
        points.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
        assert_eq!(sample_of(&points, 0.002, 0.04), sample);
        // The whole share: every voxel.
        assert_eq!(sample_of(&points, 0.002, 1.0).len(), voxels.len());
    }

    #[test]
    fn the_gate_applies_and_the_table_grows() {
        // 100 000 points on a 1 cm lattice, at voxel centres: every point its own voxel.
        let points: Vec<Point3> = (0..100_000)
            .map(|i| {
                Point3::new(
                    (i % 100) as f64 * 0.01,
                    (i / 100 % 100) as f64 * 0.01,
                    (i / 10_000) as f64 * 0.01,
                )
            })
            .collect();
        let params = DistanceFilterParams {
            min_range_m: 0.0,
            max_range_m: 0.6,
        };
        let near = |p: &Point3| p.coords.norm() <= 0.6;
        let GateAndSample {
            num_in_range: count,
            bounds,
            sample,
        } = gate_bounds_and_sample(&points, &Point3::origin(), &params, 0.01, 1.0)
            .expect("a valid voxel");
        let expected = points.iter().filter(|p| near(p)).count();
        assert!(
            expected > 20_000,
            "{expected}: more than the table's first 2^14 slots hold"
        );
        assert_eq!((count, sample.len()), (expected, expected));
        assert!(sample.iter().all(near));
        assert_eq!(bounds.expect("kept").0, Point3::origin());
        let origin = Point3::origin();
        assert!(gate_bounds_and_sample(&points, &origin, &params, 0.0, 1.0).is_none());
        assert!(gate_bounds_and_sample(&points, &origin, &params, f64::NAN, 1.0).is_none());
        let none = gate_bounds_and_sample(&points, &origin, &params, 0.01, f64::NAN);
        assert_eq!(none.expect("valid").sample, Vec::new());
        // Huge coordinates: no panic, one voxel each.
        let far = [
            Point3::new(1e300, -1e300, 0.0),
            Point3::new(-1e18, 1e18, 5.0),
        ];
        assert_eq!(sample_of(&far, 0.01, 1.0).len(), 2);
    }
}
