//! Paper step 1, second stage: voxel-grid down-sampling ("down sampling is
//! used to reduce the density of the points").

use crate::geom::Point3;

/// Voxel-grid down-sampling (paper step 1), as PCL's `VoxelGrid`: every
/// occupied cube of edge `voxel_size_m` is replaced by the centroid of its
/// points.
///
/// Default 0.005 m: a Kinect/Xtion pixel covers 1.75 mm at 1 m and 3.5 mm at
/// 2 m (fx = 570 px), so 5 mm cubes hold about 2–8 raw points on a surface
/// facing the camera at 0.5–2 m, which evens out the density between near
/// and far parts of the scene, averages the axial noise of the points in a
/// cube, and keeps the 5 mm detail the planner's scanlines (Δy = 5 mm) use.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct VoxelGridParams {
    /// Voxel edge, metres (default 0.005). Zero, negative or non-finite
    /// disables the stage (points pass through, non-finite ones dropped).
    pub voxel_size_m: f64,
}

impl Default for VoxelGridParams {
    fn default() -> Self {
        VoxelGridParams {
            voxel_size_m: 0.005,
        }
    }
}

/// Largest voxel index per axis we form keys for: beyond it (an extent of
/// more than 2^62 voxels, e.g. 1e-300 m voxels) the stage is skipped.
const MAX_AXIS_VOXELS: f64 = (1u64 << 62) as f64;

/// Scratch buffers larger than this many records (16 MB each) are freed
/// after the call instead of being kept for the next one.
const MAX_RETAINED_RECORDS: usize = 1 << 20;

/// The counting sort's per-thread scratch (see [`voxel_grid`]): the records
/// as packed, the records in key order, and the bucket histogram.
struct Scratch<K> {
    records: Vec<Record<K>>,
    sorted: Vec<Record<K>>,
    starts: Vec<u32>,
}

impl<K> Default for Scratch<K> {
    fn default() -> Self {
        Scratch {
            records: Vec::new(),
            sorted: Vec::new(),
            starts: Vec::new(),
        }
    }
}

thread_local! {
    static SCRATCH: std::cell::Cell<Scratch<u64>> = std::cell::Cell::new(Scratch::default());
    static SCRATCH32: std::cell::Cell<Scratch<u32>> = std::cell::Cell::new(Scratch::default());
}

/// 2^16: fixed-point scale of the in-voxel offsets (76 nm at 5 mm, four
/// orders below the sensor noise; 12-byte records keep the sort fast).
const FRACTION_SCALE: f64 = 65_536.0;

/// One input point, by voxel key and its offset inside the voxel in 16-bit
/// fixed point (units of `voxel / 2^16`).
#[derive(Clone, Copy, Default)]
struct Record<K> {
    key: K,
    fraction: [u16; 3],
}

/// Down-samples `points` to the centroid of each occupied voxel (paper step 1).
///
/// Frame: any (world in the pipeline); metres. The grid is anchored at the
/// minimum corner of the points' bounding box, so voxel `(i, j, k)` covers
/// `min + [i, i+1) × [j, j+1) × [k, k+1) · voxel_size_m`.
///
/// Output order: ascending voxel key `(i, j, k)` (lexicographic), and each
/// centroid is accumulated in integer fixed point (offset inside the voxel,
/// 2^-16 voxel resolution, i.e. 76 nm at 5 mm), so the output is bit-for-bit
/// the same whatever the order of the input points. Centroids are clamped to
/// the input's bounding box.
///
/// Keys and overflow: voxel indices are `u64` per axis relative to the box
/// minimum (never negative). When the three indices fit in 64 bits together
/// (extent below ~2^21 voxels per axis, i.e. 10 km at 5 mm) the packed keys
/// are put in order by one counting pass over buckets of their top bits
/// (runs of neighbouring keys, about one bucket per four points), then each
/// bucket is sorted by its full keys; otherwise (e.g. coordinates of 1e9 m) by a
/// comparison sort of the three indices. When an axis spans more than
/// 2^62 voxels the grid is meaningless and the stage is skipped: the points
/// are returned sorted lexicographically by coordinates.
///
/// Non-finite points are dropped. A non-positive or non-finite voxel size
/// disables the stage (input order kept).
pub fn voxel_grid(points: &[Point3], params: &VoxelGridParams) -> Vec<Point3> {
    let finite = |p: &Point3| p.coords.iter().all(|v| v.is_finite());
    let bounds = bounding_box(points.iter().filter(|p| finite(p)));
    let count = points.iter().filter(|p| finite(p)).count();
    let mut out = Vec::new();
    voxel_grid_where(points, finite, bounds, count, params, &mut out);
    out
}

/// [`voxel_grid`] of the points for which `keep` holds, without copying them
/// first (the pipeline fuses the distance filter in), written to `out`
/// (cleared first; the pipeline passes the same buffer every call, so its
/// pages are not faulted in again). `keep` must reject non-finite points;
/// `bounds` and `count` are the box and number of the kept points (`None`
/// and 0 when there are none).
pub(crate) fn voxel_grid_where(
    points: &[Point3],
    keep: impl Fn(&Point3) -> bool + Copy,
    bounds: Option<(Point3, Point3)>,
    count: usize,
    params: &VoxelGridParams,
    out: &mut Vec<Point3>,
) {
    out.clear();
    let kept = || points.iter().filter(move |p| keep(p));
    let size = params.voxel_size_m;
    let enabled = size > 0.0 && size.is_finite(); // false for NaN
    let Some((min, max)) = bounds else {
        return;
    };
    if !enabled {
        out.reserve(count);
        out.extend(kept().copied());
        return;
    }
    let inverse = 1.0 / size;
    // The same q as a point's index below (`Grid::record`, `split`), so the
    // box maximum gets the largest index and the bit widths hold every index
    // (both monotonic).
    let extent = (max - min) * inverse;
    if !extent.iter().all(|e| *e < MAX_AXIS_VOXELS) {
        out.reserve(count);
        out.extend(kept().copied());
        out.sort_unstable_by(|a, b| {
            a.x.total_cmp(&b.x)
                .then(a.y.total_cmp(&b.y))
                .then(a.z.total_cmp(&b.z))
        });
        return;
    }
    let bits: [u32; 3] = std::array::from_fn(|a| 64 - (extent[a] as u64).leading_zeros());
    let total_bits: u32 = bits.iter().sum();

    // At most one centroid per point: no reallocation (and copy) midway;
    // pages are only touched as far as they are written.
    out.reserve(count);
    let bbox = (min, max);
    // Packed keys, and counts up to 2^30 (bucket numbers and positions in
    // u32); below 2^47 voxels per axis the offsets × 2^16 fit an i64.
    if total_bits <= 64 && count < 1 << 30 && extent.iter().all(|e| *e < FIXED_AXIS_VOXELS) {
        let grid = Grid::new(min, inverse, bits, count);
        // Measured and dropped: one slab of x indices per thread (rayon) was
        // 20 % slower on the shared 2-core machine (other builds running):
        // each slab rereads the input, and the pass is memory-bound.
        // Keys of up to 32 bits (a table top at 2 mm: 27) sort as
        // 12-byte records instead of 16: a quarter less memory traffic.
        if total_bits <= 32 {
            bucket_sort::<u32>(&SCRATCH32, kept(), count, &grid, size, bbox, out);
        } else {
            bucket_sort::<u64>(&SCRATCH, kept(), count, &grid, size, bbox, out);
        }
    } else {
        let split = |p: &Point3| -> ([u64; 3], [u16; 3]) {
            let mut index = [0u64; 3];
            let mut fraction = [0u16; 3];
            for a in 0..3 {
                let q = (p[a] - min[a]) * inverse;
                // q ≥ 0 and < 2^62: truncation is the floor, exact.
                let i = q as i64 as u64;
                index[a] = i;
                fraction[a] = ((q - i as f64) * FRACTION_SCALE) as u16; // saturating cast
            }
            (index, fraction)
        };
        let mut records: Vec<Record<[u64; 3]>> = Vec::with_capacity(count);
        records.extend(kept().map(|p| {
            let (key, fraction) = split(p);
            Record { key, fraction }
        }));
        records.sort_unstable_by_key(|r| r.key);
        accumulate(&records, size, bbox, out, |key| key);
    }
}

/// Voxels per axis below which the packed-key path computes a point's voxel
/// index and its 16-bit offset with one float-to-integer conversion of the
/// offset in units of 2^-16 voxel (< 2^63).
const FIXED_AXIS_VOXELS: f64 = (1u64 << 47) as f64;

/// The packed-key grid: where a point's index and offset come from, how the
/// indices pack into one key `(i, j, k)` (lexicographic order is key order),
/// and the buckets of the counting sort.
///
/// Buckets are the top bits of the key, `key >> bucket_shift`, with the
/// smallest shift that leaves at most `points / 4 + 32 768` of them: a few
/// neighbouring voxels of a column on an object's surface, a few neighbouring
/// columns of a table top, coarser runs for a sparse cloud over a wide box.
/// Measured against `2 × points + 65 536` (one or two voxel columns a bucket):
/// fewer buckets to count, add up and step over outweigh the longer sorts
/// inside them, 50.96 → 49.93 M instructions a plan on the vase scene at 2 mm
/// (callgrind; `points / 8 + 16 384`: 50.15 M). Every bucket is a prefix range
/// of keys, so bucket order followed by key order inside each bucket is key order.
struct Grid {
    min: [f64; 3],
    /// 2^16 / voxel size: a coordinate's offset from `min`, in 2^-16 voxels.
    fixed_scale: f64,
    /// Left shift of each axis's index in the key (0 for an axis of one voxel).
    shift: [u32; 3],
    /// Mask of each axis's index after its shift.
    mask: [u64; 3],
    bucket_shift: u32,
    num_buckets: usize,
}

impl Grid {
    /// `bits` are the widths of the largest index per axis (≤ 64 in all).
    fn new(min: Point3, inverse: f64, bits: [u32; 3], num_points: usize) -> Grid {
        let shift = [
            if bits[0] == 0 { 0 } else { bits[1] + bits[2] },
            if bits[1] == 0 { 0 } else { bits[2] },
            0,
        ];
        let mask: [u64; 3] = std::array::from_fn(|a| {
            if bits[a] == 0 {
                0
            } else {
                u64::MAX >> (64 - bits[a])
            }
        });
        // The largest key: every index at its largest (all ones in its bits).
        let top = (0..3).fold(0u64, |key, a| key | (mask[a] << shift[a]));
        let limit = num_points as u64 / 4 + 32_768;
        // s = 63 leaves at most 2 buckets.
        let bucket_shift = (0..63).find(|&s| top >> s < limit).unwrap_or(63);
        Grid {
            min: min.coords.into(),
            // × 2^16 is exact, so (offset × inverse) × 2^16 = offset × fixed_scale.
            fixed_scale: inverse * FRACTION_SCALE,
            shift,
            mask,
            bucket_shift,
            num_buckets: (top >> bucket_shift) as usize + 1, // ≤ limit
        }
    }

    /// The key and in-voxel offsets (2^-16 voxel) of a kept point.
    #[inline(always)]
    fn record(&self, p: &Point3) -> (u64, [u16; 3]) {
        let mut key = 0u64;
        let mut fraction = [0u16; 3];
        for a in 0..3 {
            // t = floor(q · 2^16) for q = (p − min) / size in [0, 2^47): q · 2^16
            // is exact, so t >> 16 = floor(q) (the voxel index) and its low 16
            // bits are floor((q − floor q) · 2^16) (the offset); truncation is
            // the floor as t ≥ 0, and through i64 a single instruction.
            let t = ((p[a] - self.min[a]) * self.fixed_scale) as i64 as u64;
            key |= (t >> 16) << self.shift[a];
            fraction[a] = t as u16; // the low 16 bits
        }
        (key, fraction)
    }

    #[inline(always)]
    fn bucket(&self, key: u64) -> usize {
        (key >> self.bucket_shift) as usize
    }

    #[inline(always)]
    fn decode(&self, key: u64) -> [u64; 3] {
        std::array::from_fn(|a| (key >> self.shift[a]) & self.mask[a])
    }
}

/// A packed key: `u32` when the three indices fit 32 bits, else `u64`.
trait Key: Copy + Default + Ord + 'static {
    /// `key` fits (the grid's bit widths say so).
    fn narrow(key: u64) -> Self;
    fn wide(self) -> u64;
}

impl Key for u32 {
    #[inline(always)]
    fn narrow(key: u64) -> u32 {
        key as u32 // total_bits ≤ 32: exact
    }
    #[inline(always)]
    fn wide(self) -> u64 {
        u64::from(self)
    }
}

impl Key for u64 {
    #[inline(always)]
    fn narrow(key: u64) -> u64 {
        key
    }
    #[inline(always)]
    fn wide(self) -> u64 {
        self
    }
}

/// The counting sort of [`voxel_grid`]'s records by bucket ([`Grid`]), then
/// by key inside each bucket, and the centroids, bucket by bucket (scratch
/// kept per thread between calls: 2 × 12–16 B per point and the histogram
/// would otherwise be fresh pages, i.e. page faults, every call).
///
/// Written by hand: the voxel grid is on the planner's hot path, and one
/// counting pass over short runs of keys ([`Grid`]) plus tiny sorts take a
/// fraction of the time of a comparison sort or a hash map, and measured
/// 26–37 % faster than a three-pass LSD radix sort on the vase scene
/// (2026-12-15), with the same output.
fn bucket_sort<'p, K: Key>(
    scratch: &'static std::thread::LocalKey<std::cell::Cell<Scratch<K>>>,
    kept: impl Iterator<Item = &'p Point3>,
    count: usize,
    grid: &Grid,
    size: f64,
    bbox: (Point3, Point3),
    out: &mut Vec<Point3>,
) {
    let mut taken = scratch.take();
    let Scratch {
        records,
        sorted,
        starts,
    } = &mut taken;
    starts.clear();
    starts.resize(grid.num_buckets + 1, 0);
    records.clear();
    records.reserve(count);
    // Pack and count in one read of the input.
    for p in kept {
        let (key, fraction) = grid.record(p);
        starts[grid.bucket(key) + 1] += 1;
        records.push(Record {
            key: K::narrow(key),
            fraction,
        });
    }
    // starts[b + 1] is now the end of bucket b; scattering moves starts[b]
    // from the start of bucket b to its end.
    let mut running = 0u32;
    for s in starts.iter_mut() {
        running += *s;
        *s = running;
    }
    let n = records.len();
    if sorted.len() < n {
        sorted.resize(n, Record::default());
    }
    for r in records.iter() {
        let b = grid.bucket(r.key.wide());
        sorted[starts[b] as usize] = *r;
        starts[b] += 1;
    }
    let decode = |key: K| grid.decode(key.wide());
    // A bucket's keys differ only in their low `bucket_shift` bits. A big
    // bucket (a column along a wall seen edge-on: the vase's holds up to 180
    // voxels) is put in order by counting those bits into `records`, free
    // since the scatter, when there are at most 8 counters per record;
    // the usual handful of records by insertion sort (`sort_bucket`).
    let low_values = 1usize.checked_shl(grid.bucket_shift).unwrap_or(usize::MAX);
    let low_mask = (low_values as u64).wrapping_sub(1);
    let mut counts: Vec<u32> = Vec::new();
    let mut begin = 0;
    for &end in &starts[..grid.num_buckets] {
        let end = end as usize;
        let len = end - begin;
        if len == 0 {
            // Many buckets are empty (the keys of the box's empty space): skip them
            // at one comparison each.
            continue;
        }
        if len > 32 && low_values / 8 <= len {
            counts.clear();
            counts.resize(low_values + 1, 0);
            for r in &sorted[begin..end] {
                counts[(r.key.wide() & low_mask) as usize + 1] += 1;
            }
            let mut running = 0u32;
            for c in counts.iter_mut() {
                running += *c;
                *c = running;
            }
            for r in &sorted[begin..end] {
                let c = &mut counts[(r.key.wide() & low_mask) as usize];
                records[begin + *c as usize] = *r;
                *c += 1;
            }
            accumulate(&records[begin..end], size, bbox, out, decode);
        } else {
            let bucket = &mut sorted[begin..end];
            sort_bucket(bucket);
            accumulate(bucket, size, bbox, out, decode);
        }
        begin = end;
    }
    if records.capacity() <= MAX_RETAINED_RECORDS {
        scratch.set(taken);
    }
}

/// The grid corner for points whose box starts at `lo`, on the grid [`voxel_grid`]
/// anchors at `grid_lo` (≤ `lo`): `grid_lo` plus whole voxels, at most `lo`, so that a
/// subset of the points falls into the same voxels as the whole set (up to rounding).
/// `lo` when the stage is disabled.
pub(crate) fn grid_anchor(grid_lo: &Point3, lo: &Point3, params: &VoxelGridParams) -> Point3 {
    let size = params.voxel_size_m;
    if !(size > 0.0 && size.is_finite()) {
        return *lo;
    }
    Point3::from(std::array::from_fn::<f64, 3, _>(|a| {
        let whole = ((lo[a] - grid_lo[a]) / size).floor();
        let corner = grid_lo[a] + whole * size;
        // Rounding may not put the corner past the points (a negative offset).
        if corner.is_finite() && corner <= lo[a] {
            corner
        } else {
            lo[a]
        }
    }))
}

/// Axis-aligned bounding box `(min, max)` of some points, `None` when empty.
pub(crate) fn bounding_box<'a>(
    points: impl Iterator<Item = &'a Point3>,
) -> Option<(Point3, Point3)> {
    let mut it = points;
    let first = *it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p))))
}

/// Turns key-sorted records into one centroid per run of equal keys.
fn accumulate<K: Copy + PartialEq>(
    records: &[Record<K>],
    size: f64,
    (min, max): (Point3, Point3),
    out: &mut Vec<Point3>,
    decode: impl Fn(K) -> [u64; 3],
) {
    let mut start = 0;
    while start < records.len() {
        let key = records[start].key;
        let first = records[start].fraction;
        let mut end = start + 1;
        // Bound: a voxel holds < 2^48 points, so the u64 sums cannot overflow.
        let mut sum = first.map(u64::from);
        while end < records.len() && records[end].key == key {
            for (s, f) in sum.iter_mut().zip(records[end].fraction) {
                *s += u64::from(f);
            }
            end += 1;
        }
        let count = end - start;
        let index = decode(key);
        // A lone point (most voxels of a fine grid) needs no division by n = 1.
        let mean: [f64; 3] = if count == 1 {
            first.map(f64::from)
        } else {
            // count and the sums are below 2^48: exact through i64, one instruction each
            // (unlike u64 and usize).
            let n = count as i64 as f64;
            sum.map(|s| s as i64 as f64 / n)
        };
        let centroid: [f64; 3] = std::array::from_fn(|a| {
            // Dividing by 2^16 is multiplying by 2^-16, exactly.
            let offset = mean[a] * (1.0 / FRACTION_SCALE);
            // index < 2^62: exact through i64, one instruction (unlike u64).
            let v = min[a] + (index[a] as i64 as f64 + offset) * size;
            // `f64::clamp` (v is finite and min ≤ max) without its assertion.
            if v < min[a] {
                min[a]
            } else if v > max[a] {
                max[a]
            } else {
                v
            }
        });
        out.push(Point3::from(centroid));
        start = end;
    }
}

/// Sorts one bucket by key: insertion sort for the usual handful of records,
/// a comparison sort for a big one (a column along a wall seen edge-on), so
/// no input is quadratic.
fn sort_bucket<K: Copy + Ord>(records: &mut [Record<K>]) {
    if records.len() > 32 {
        records.sort_unstable_by_key(|r| r.key);
        return;
    }
    for x in 1..records.len() {
        let r = records[x];
        let mut y = x;
        while y > 0 && records[y - 1].key > r.key {
            records[y] = records[y - 1];
            y -= 1;
        }
        records[y] = r;
    }
}

#[cfg(test)]
mod tests;
