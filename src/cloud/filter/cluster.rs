//! Paper step 1, last stage: keep the object. The paper's scenes hold one
//! object; real scans hold several, so the points left after the table
//! removal are split into Euclidean clusters and one is chosen.

use std::collections::HashMap;

use crate::geom::{Point3, Vector3};

/// "No cell" (a non-finite point) or "no component yet" in the `u32` tables.
const NONE: u32 = u32::MAX;

/// Euclidean clustering and the choice of the object (paper step 1).
///
/// Defaults for the 5 mm voxel grid: neighbouring voxel centroids on a
/// surface are 5–7 mm apart (up to 8.7 mm across a cube diagonal), so a
/// tolerance of 2 voxels, 0.01 m, keeps a bottle's surface connected even
/// where it curves away from the camera and the sampling thins out, while
/// objects on a table stand centimetres apart and a wall or shelf behind them
/// tens of centimetres. `min_points` = 50 voxels is a visible patch of about
/// 3.5 × 3.5 cm; smaller clusters are sensor speckle or table remnants.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClusterParams {
    /// Two points are neighbours when at most this far apart, metres (default
    /// 0.01). Zero, negative or non-finite forms no clusters.
    pub tolerance_m: f64,
    /// Clusters with fewer points are dropped (default 50).
    pub min_points: usize,
    /// Which cluster is the object (default `nearest_view_axis`).
    pub selection: ClusterSelection,
}

impl Default for ClusterParams {
    fn default() -> Self {
        ClusterParams {
            tolerance_m: 0.01,
            min_points: 50,
            selection: ClusterSelection::NearestViewAxis,
        }
    }
}

/// The rule that picks the object among the clusters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClusterSelection {
    /// The cluster with the most points (ties: the first in order).
    Largest,
    /// The cluster whose centroid is nearest the camera's optical axis: the
    /// smallest perpendicular distance from the ray camera → view axis (a
    /// centroid behind the camera counts its distance to the camera); ties by
    /// size (larger first; distances compared at 1 mm resolution), then
    /// order. A robot centres its target in view.
    NearestViewAxis,
}

/// One Euclidean cluster of a point set.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct Cluster {
    /// Indices into the clustered points, ascending.
    pub indices: Vec<usize>,
    /// Mean of the cluster's points, same frame as the points (world), metres.
    pub centroid: Point3,
    /// Minimum corner of the cluster's axis-aligned bounding box, metres.
    pub min: Point3,
    /// Maximum corner of the cluster's axis-aligned bounding box, metres.
    pub max: Point3,
}

impl Cluster {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// True when the cluster has no points (never for a returned cluster).
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }
}

/// Resolution of the view-axis distance in [`select_object`], metres.
const AXIS_DISTANCE_RESOLUTION_M: f64 = 0.001;

/// Dense grids of more cells than this (16 MB) are not kept for the next call.
const MAX_RETAINED_GRID: usize = 1 << 22;

/// A dense grid of up to this many cells (16 MB, the most kept for the next call) is
/// used whatever the number of points: a few table remnants a metre apart span millions of
/// cells, and probing the grid is several times cheaper than hashing every neighbour.
const DENSE_GRID_CELLS: usize = MAX_RETAINED_GRID;

thread_local! {
    /// [`euclidean_clusters`]' dense cell grid, all [`NONE`], kept between calls.
    static GRID: std::cell::Cell<Vec<u32>> = const { std::cell::Cell::new(Vec::new()) };
}

type CellKey = [i64; 3];

/// The key of a non-finite point in [`euclidean_clusters`]: no finite point's (their cell
/// indices stay within ±2^40).
const NO_KEY: CellKey = [i64::MAX; 3];
type CellMap = HashMap<CellKey, u32, foldhash::fast::FixedState>;

/// Splits `points` (world frame, metres) into Euclidean clusters: the
/// connected components of the graph joining points at most `tolerance_m`
/// apart (PCL's `EuclideanClusterExtraction`), keeping those with at least
/// `min_points` points.
///
/// Neighbours are found on a hash grid of cells `tolerance_m` wide (the 27
/// cells around a point's cell), which costs O(n · points per cell) and no
/// tree. Cell indices are `i64` from a saturating float conversion, so huge
/// coordinates cannot overflow (points beyond ±9.2e18 cells share edge cells,
/// which only costs time; the distance test stays exact). Non-finite points
/// are in no cluster.
///
/// Order: by size, largest first, ties by the smallest index; the result
/// depends only on the point set and its order, never on hashing.
///
/// Method: cells of edge `tolerance_m / √3` (less a 0.1 % margin), so that
/// all points of one cell are within the tolerance of each other and connect
/// without a test; two cells up to two apart on each axis are joined (union
/// find) as soon as one pair of their points is within the tolerance. That is
/// the same graph's connected components as a point-by-point flood fill, for
/// a few hash look-ups per cell instead of a distance test per pair of
/// neighbouring points (measured 8.7 ms → 1.2 ms for a 20 000-point object
/// at a 2 mm voxel grid). Beyond 2^40 cells from the origin (float rounding of the
/// cell index would eat the margin) the flood fill of 27 tolerance-wide cells
/// is used instead; both give identical clusters.
pub fn euclidean_clusters(points: &[Point3], params: &ClusterParams) -> Vec<Cluster> {
    let tolerance = params.tolerance_m;
    if !(tolerance > 0.0 && tolerance.is_finite()) || points.is_empty() {
        return Vec::new();
    }
    const MAX_CELL: f64 = (1u64 << 40) as f64;
    let finite = |p: &Point3| p.coords.iter().all(|v| v.is_finite());
    let inverse = 1.0 / (tolerance / 3f64.sqrt() * (1.0 - 1e-3));
    let mut keys: Vec<[i64; 3]> = Vec::with_capacity(points.len());
    let mut lo = [i64::MAX; 3];
    let mut hi = [i64::MIN; 3];
    for p in points {
        if !finite(p) {
            keys.push(NO_KEY);
            continue;
        }
        let q = p.coords * inverse;
        if !q.iter().all(|v| v.abs() < MAX_CELL) {
            return euclidean_clusters_flood(points, params);
        }
        // floor(q), exact for |q| < 2^40 and without a libm call: truncate,
        // then step down where truncation rounded a negative q up.
        let key: [i64; 3] = std::array::from_fn(|a| {
            let t = q[a] as i64;
            t - i64::from(t as f64 > q[a])
        });
        for a in 0..3 {
            lo[a] = lo[a].min(key[a]);
            hi[a] = hi[a].max(key[a]);
        }
        keys.push(key);
    }
    if lo[0] > hi[0] {
        return Vec::new(); // no finite point
    }

    // Cell ids in order of first appearance; a dense grid over the occupied
    // box (padded by the 2-cell reach) when it is small, else a hash map.
    let dims: [i64; 3] = std::array::from_fn(|a| hi[a] - lo[a] + 5);
    let volume = dims.iter().fold(1f64, |v, &d| v * d as f64);
    let n = points.len();
    let dense = volume <= (8 * n + 65_536).max(DENSE_GRID_CELLS) as f64;
    let index_of = |k: &[i64; 3]| -> usize {
        (((k[0] - lo[0] + 2) * dims[1] + (k[1] - lo[1] + 2)) * dims[2] + (k[2] - lo[2] + 2))
            as usize
    };
    // The dense grid is this thread's buffer of the last call, all NONE
    // (each call resets the cells it set): no 1 MB fill, and no fresh pages,
    // per call.
    let mut grid: Vec<u32> = GRID.take();
    if dense && grid.len() < volume as usize {
        grid.resize(volume as usize, NONE);
    }
    let mut map: CellMap = HashMap::with_hasher(Default::default());
    let mut cell_keys: Vec<CellKey> = Vec::new();
    let cell_of: Vec<u32> = keys
        .iter()
        .map(|key| {
            if *key == NO_KEY {
                return NONE; // a non-finite point
            }
            let next = cell_keys.len() as u32;
            let slot = if dense {
                &mut grid[index_of(key)]
            } else {
                map.entry(*key).or_insert(NONE)
            };
            if *slot == NONE {
                *slot = next;
                cell_keys.push(*key);
            }
            *slot
        })
        .collect();
    drop(keys);

    // Members of each cell, compressed rows, ascending point index.
    let num_cells = cell_keys.len();
    let (start, members) = cell_members(&cell_of, num_cells);

    // Union find over cells: each unordered pair of cells within reach is
    // visited once (offsets lexicographically after zero).
    fn find(parent: &mut [u32], mut c: u32) -> u32 {
        while parent[c as usize] != c {
            let up = parent[parent[c as usize] as usize];
            parent[c as usize] = up; // path halving
            c = up;
        }
        c
    }
    let offsets: Vec<[i64; 3]> = (-2..=2i64)
        .flat_map(|x| (-2..=2i64).flat_map(move |y| (-2..=2i64).map(move |z| [x, y, z])))
        .filter(|o| *o > [0, 0, 0])
        .collect();
    // Two sweeps: the 13 touching neighbours first (nearly always joined at
    // the first pair tried), then the cells two apart, most of which are by
    // then in the same component and cost no distance test.
    let (near, far): (Vec<[i64; 3]>, Vec<[i64; 3]>) = offsets
        .into_iter()
        .partition(|o| o.iter().all(|d| d.abs() <= 1));
    // In the dense grid an offset is a fixed step of the cell's index (the
    // 2-cell padding keeps every probe inside the grid); unused otherwise.
    let step = |o: &[i64; 3]| {
        if dense {
            (o[0] * dims[1] + o[1]) * dims[2] + o[2]
        } else {
            0
        }
    };
    let near_steps: Vec<i64> = near.iter().map(step).collect();
    let far_steps: Vec<i64> = far.iter().map(step).collect();
    let tolerance_sq = tolerance * tolerance;
    let mut parent: Vec<u32> = (0..num_cells as u32).collect();
    for (offsets, steps) in [(&near, &near_steps), (&far, &far_steps)] {
        for (c, key) in cell_keys.iter().enumerate() {
            let own = &members[start[c]..start[c + 1]];
            let base = if dense { index_of(key) as i64 } else { 0 };
            // The root of c's component, kept up to date across the joins
            // below (a join only ever links the larger root under the smaller).
            let mut rc = find(&mut parent, c as u32);
            for (o, &step) in offsets.iter().zip(steps) {
                let found = if dense {
                    let d = grid[(base + step) as usize];
                    (d != NONE).then_some(d)
                } else {
                    map.get(&[key[0] + o[0], key[1] + o[1], key[2] + o[2]])
                        .copied()
                };
                let Some(d) = found else { continue };
                let rd = find(&mut parent, d);
                if rc == rd {
                    continue;
                }
                let other = &members[start[d as usize]..start[d as usize + 1]];
                let touching = own.iter().any(|&i| {
                    let p = points[i as usize];
                    other
                        .iter()
                        .any(|&j| (points[j as usize] - p).norm_squared() <= tolerance_sq)
                });
                if touching {
                    let (a, b) = (rc.min(rd), rc.max(rd));
                    parent[b as usize] = a;
                    rc = a;
                }
            }
        }
    }

    if dense {
        for key in &cell_keys {
            grid[index_of(key)] = NONE;
        }
    }
    if grid.len() <= MAX_RETAINED_GRID {
        GRID.set(grid);
    }

    // Components in order of their smallest point index: cells are numbered in order of
    // their first point, so that is the order of their smallest cell. Each cell's root is
    // found once, and each component is sized from its cells before its (ascending)
    // indices are filled in; those under `min_points` get none.
    let mut component_of_root = vec![NONE; num_cells];
    let mut component_of_cell = vec![NONE; num_cells];
    let mut sizes: Vec<usize> = Vec::new();
    for c in 0..num_cells {
        let root = find(&mut parent, c as u32) as usize;
        if component_of_root[root] == NONE {
            component_of_root[root] = sizes.len() as u32;
            sizes.push(0);
        }
        let k = component_of_root[root];
        component_of_cell[c] = k;
        sizes[k as usize] += start[c + 1] - start[c];
    }
    let min_points = params.min_points.max(1);
    let kept = |k: usize| sizes[k] >= min_points;
    let mut groups: Vec<Vec<usize>> = (0..sizes.len())
        .map(|k| Vec::with_capacity(if kept(k) { sizes[k] } else { 0 }))
        .collect();
    for (i, &c) in cell_of.iter().enumerate() {
        if c == NONE {
            continue;
        }
        let k = component_of_cell[c as usize] as usize;
        if kept(k) {
            groups[k].push(i);
        }
    }
    let mut clusters: Vec<Cluster> = groups
        .into_iter()
        .filter(|g| !g.is_empty())
        .map(|g| summarise(points, g))
        .collect();
    clusters.sort_by(|a, b| b.len().cmp(&a.len()).then(a.indices[0].cmp(&b.indices[0])));
    clusters
}

/// The points of each cell as compressed rows: cell `c` holds
/// `members[start[c]..start[c + 1]]`, point indices ascending. `cell_of` gives
/// each point's cell ([`NONE`] for a non-finite point).
fn cell_members(cell_of: &[u32], num_cells: usize) -> (Vec<usize>, Vec<u32>) {
    let mut start = vec![0usize; num_cells + 1];
    for &c in cell_of {
        if c != NONE {
            start[c as usize + 1] += 1;
        }
    }
    for c in 0..num_cells {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut members = vec![0u32; start[num_cells]];
    for (i, &c) in cell_of.iter().enumerate() {
        if c != NONE {
            members[fill[c as usize]] = i as u32;
            fill[c as usize] += 1;
        }
    }
    (start, members)
}

/// [`euclidean_clusters`] by a breadth-first flood fill over a hash grid of
/// tolerance-wide cells (the 27 cells around a point's cell): the fallback
/// for coordinates beyond 2^40 cells, and the reference the fast path is
/// tested against.
fn euclidean_clusters_flood(points: &[Point3], params: &ClusterParams) -> Vec<Cluster> {
    let tolerance = params.tolerance_m;
    if !(tolerance > 0.0 && tolerance.is_finite()) || points.is_empty() {
        return Vec::new();
    }
    let n = points.len();
    let finite = |p: &Point3| p.coords.iter().all(|v| v.is_finite());

    // Cell of every point; cells numbered in order of first appearance.
    let mut cells: CellMap = HashMap::with_capacity_and_hasher(n / 2 + 1, Default::default());
    let mut cell_keys: Vec<CellKey> = Vec::new();
    let cell_of: Vec<u32> = points
        .iter()
        .map(|p| {
            if !finite(p) {
                return NONE;
            }
            let key: CellKey = std::array::from_fn(|a| (p[a] / tolerance).floor() as i64);
            *cells.entry(key).or_insert_with(|| {
                cell_keys.push(key);
                (cell_keys.len() - 1) as u32
            })
        })
        .collect();

    // Members of each cell, compressed rows, ascending point index.
    let num_cells = cell_keys.len();
    let (start, members) = cell_members(&cell_of, num_cells);

    // Neighbouring cells (including itself) of every cell, compressed rows.
    let mut neighbour_start = Vec::with_capacity(num_cells + 1);
    let mut neighbours: Vec<u32> = Vec::with_capacity(num_cells * 9);
    neighbour_start.push(0);
    for key in &cell_keys {
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                for dz in -1..=1i64 {
                    let probe = [
                        key[0].saturating_add(dx),
                        key[1].saturating_add(dy),
                        key[2].saturating_add(dz),
                    ];
                    // Saturation can map two offsets to one cell: skip repeats.
                    if let Some(&c) = cells.get(&probe) {
                        let row = &neighbours[neighbour_start[neighbour_start.len() - 1]..];
                        if !row.contains(&c) {
                            neighbours.push(c);
                        }
                    }
                }
            }
        }
        neighbour_start.push(neighbours.len());
    }

    // Breadth-first flood fill in index order.
    let tolerance_sq = tolerance * tolerance;
    let mut label = vec![NONE; n];
    let mut clusters = Vec::new();
    let mut queue: Vec<u32> = Vec::new();
    for seed in 0..n {
        if label[seed] != NONE || cell_of[seed] == NONE {
            continue;
        }
        let id = clusters.len() as u32;
        label[seed] = id;
        queue.clear();
        queue.push(seed as u32);
        let mut head = 0;
        while head < queue.len() {
            let i = queue[head] as usize;
            head += 1;
            let p = points[i];
            let c = cell_of[i] as usize;
            for &nc in &neighbours[neighbour_start[c]..neighbour_start[c + 1]] {
                let nc = nc as usize;
                for &j in &members[start[nc]..start[nc + 1]] {
                    if label[j as usize] == NONE
                        && (points[j as usize] - p).norm_squared() <= tolerance_sq
                    {
                        label[j as usize] = id;
                        queue.push(j);
                    }
                }
            }
        }
        if queue.len() >= params.min_points.max(1) {
            let mut indices: Vec<usize> = queue.iter().map(|&i| i as usize).collect();
            indices.sort_unstable();
            clusters.push(summarise(points, indices));
        } else {
            // Keep the labels (so the points are not revisited) but no cluster.
            clusters.push(Cluster {
                indices: Vec::new(),
                centroid: Point3::origin(),
                min: Point3::origin(),
                max: Point3::origin(),
            });
        }
    }
    clusters.retain(|c| !c.indices.is_empty());
    clusters.sort_by(|a, b| b.len().cmp(&a.len()).then(a.indices[0].cmp(&b.indices[0])));
    clusters
}

/// Centroid and bounding box of a non-empty index set.
fn summarise(points: &[Point3], indices: Vec<usize>) -> Cluster {
    let first = points[indices[0]];
    let (mut min, mut max, mut sum) = (first, first, Vector3::zeros());
    for &i in &indices {
        let p = &points[i];
        min = min.inf(p);
        max = max.sup(p);
        sum += p.coords;
    }
    let centroid = Point3::from(sum / indices.len() as f64).sup(&min).inf(&max);
    Cluster {
        indices,
        centroid,
        min,
        max,
    }
}

/// Perpendicular distance of `p` from the ray `origin + t · axis`, t ≥ 0
/// (`axis` need not be unit); distance to `origin` when `p` is behind it.
fn distance_from_ray(p: &Point3, origin: &Point3, axis: &Vector3) -> f64 {
    let d = p - origin;
    let along = d.dot(axis);
    if along <= 0.0 {
        return d.norm();
    }
    (d - axis * (along / axis.norm_squared())).norm()
}

/// Picks the object among `clusters` (paper step 1: the target object),
/// returning its index, or `None` when there are no clusters.
///
/// `camera_in_world` and `view_axis_in_world` (the optical axis, camera +Z,
/// any length) are in the clusters' frame. With
/// [`ClusterSelection::NearestViewAxis`] and a zero or non-finite view axis
/// the largest cluster is taken.
pub fn select_object(
    clusters: &[Cluster],
    camera_in_world: &Point3,
    view_axis_in_world: &Vector3,
    selection: ClusterSelection,
) -> Option<usize> {
    if clusters.is_empty() {
        return None;
    }
    let axis_ok =
        view_axis_in_world.norm_squared() > 0.0 && view_axis_in_world.iter().all(|v| v.is_finite());
    let largest = || {
        // First of the largest: min by (−size, index).
        (0..clusters.len()).min_by_key(|&i| (std::cmp::Reverse(clusters[i].len()), i))
    };
    match selection {
        ClusterSelection::Largest => largest(),
        ClusterSelection::NearestViewAxis if !axis_ok => largest(),
        ClusterSelection::NearestViewAxis => (0..clusters.len()).min_by_key(|&i| {
            let d = distance_from_ray(&clusters[i].centroid, camera_in_world, view_axis_in_world);
            // Distances compared at 1 mm resolution (`as` saturates), so
            // near-equal ones are a tie that the larger cluster wins.
            let bin = (d / AXIS_DISTANCE_RESOLUTION_M).floor() as u64;
            (bin, std::cmp::Reverse(clusters[i].len()), i)
        }),
    }
}

#[cfg(test)]
mod tests;
