//! What the virtual views share of the fused cloud's coordinates (paper Sec. V, eq. 8): every
//! virtual object frame has the centroid O_c as origin and the principal axis as Y, and differs
//! from the others only by its X and Z (a turn about Y). So p − O_c and the object-frame y of
//! every point are the same in every view and are computed once ([`ViewColumns::new`]); a view
//! computes only x for every point and z for the contact points.
//!
//! [`ViewColumns::thin`] and [`ViewColumns::contact_sums`] give, bit for bit, what
//! `concave_hull::thin_projection` and `ContactSums::new` give on the view's object-frame
//! points (the tests below check both against them): the same arithmetic on the same values,
//! only with the view-invariant part done once and the points visited in order of y. The
//! thinning then leaves out the interior points that cannot change the view's alpha shape
//! ([`Lattice`]; the test checks the boundary edges are the same).

use super::lattice::Lattice;
use super::order::order_by_key;
use crate::geom::{Point3, Vector3};
use crate::planner::concave_hull::Xy;
use crate::planner::force_balance::ContactSums;
use crate::planner::graspable_zone::GraspableZone;

/// The view-invariant columns of the points every virtual view plans on.
pub(super) struct ViewColumns {
    /// The views' common Y axis, world frame (unit).
    y_in_world: Vector3,
    /// Point indices (input order) in ascending object-frame y (as numbers; ties: ascending
    /// index). Every column below is in this order.
    by_y: Vec<u32>,
    /// The inverse of `by_y`: the position of each input index.
    position: Vec<u32>,
    /// p − O_c per point, world frame, metres: its x, y and z components, each a column (so
    /// that a view's coordinates are computed two points an instruction).
    offsets: [Vec<f64>; 3],
    /// Object-frame y = Y·(p − O_c) per point, metres: every view's y.
    ys: Vec<f64>,
    /// The thinning's rows, when the thinning runs (`Some` unless its cell is not positive or
    /// there are fewer than 64 points, `thin_projection`'s own conditions).
    rows: Option<ThinRows>,
}

/// The y half of `thin_projection`'s grid (cell `cell_m`): its rows, each a run of
/// `ViewColumns::by_y`, and every point's squared offset from its row's centre line.
struct ThinRows {
    cell_m: f64,
    /// Rows of the grid, as `thin_projection` counts them (a float: its size guard).
    ny: f64,
    /// Row r holds the points `row_start[r]..row_start[r + 1]` (order of `by_y`).
    row_start: Vec<usize>,
    /// dy² of each point (order of `by_y`), cells².
    dy2: Vec<f64>,
}

impl ViewColumns {
    /// The columns of `points_in_world` for frames with origin `origin_in_world` and Y axis
    /// `y_in_world` (both exactly as every view's [`ObjectFrame`] holds them), thinned on a
    /// grid of `hull_grid_m` (`PlannerParams::hull_grid_m`).
    ///
    /// [`ObjectFrame`]: crate::planner::object_frame::ObjectFrame
    pub(super) fn new(
        points_in_world: &[Point3],
        origin_in_world: &Point3,
        y_in_world: &Vector3,
        hull_grid_m: f64,
    ) -> ViewColumns {
        // As `ObjectFrame::to_object`: d = p − origin, y = Y·d.
        let ys_in_input: Vec<f64> = points_in_world
            .iter()
            .map(|p| y_in_world.dot(&(p - origin_in_world)))
            .collect();
        // Ascending (y, index), y compared as numbers (−0 = +0, as `thin_projection`'s keys
        // compare them): the integer key of `total_cmp` of y + 0 (which is +0 for −0), its
        // sign bit flipped so that unsigned order is that signed order.
        let keys: Vec<u64> = ys_in_input
            .iter()
            .map(|y| {
                let b = (y + 0.0).to_bits() as i64;
                ((b ^ ((((b >> 63) as u64) >> 1) as i64)) as u64) ^ (1 << 63)
            })
            .collect();
        let by_y = order_by_key(&keys);
        let mut position = vec![0u32; by_y.len()];
        for (k, &i) in by_y.iter().enumerate() {
            position[i as usize] = k as u32;
        }
        let offsets = [0, 1, 2].map(|c| {
            by_y.iter()
                .map(|&i| points_in_world[i as usize][c] - origin_in_world[c])
                .collect::<Vec<f64>>()
        });
        let ys: Vec<f64> = by_y.iter().map(|&i| ys_in_input[i as usize]).collect();
        let rows = (hull_grid_m > 0.0 && ys.len() >= 64).then(|| {
            // `thin_projection`'s y extent, in its order of evaluation (input order).
            let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
            for &y in &ys_in_input {
                min = min.min(y);
                max = max.max(y);
            }
            let ny = ((max - min) / hull_grid_m).floor() + 1.0;
            let inv = 1.0 / hull_grid_m;
            let mut row_start = vec![0];
            let mut dy2 = Vec::with_capacity(ys.len());
            for (k, &y) in ys.iter().enumerate() {
                let fy = (y - min) * inv;
                // As `thin_projection`: fy ≥ 0, truncation is floor; the last row is closed.
                // Rows never decrease along `by_y`; a row far beyond the grid's size guard
                // (ny ≤ 4n + 4096) is never used.
                let iy = (fy as i64)
                    .min(ny as i64 - 1)
                    .min(ys.len() as i64 * 4 + 4096);
                while (row_start.len() as i64) <= iy {
                    row_start.push(k);
                }
                let dy = fy - iy as f64 - 0.5;
                dy2.push(dy * dy);
            }
            while (row_start.len() as f64) <= ny && row_start.len() <= ys.len() * 4 + 4097 {
                row_start.push(ys.len());
            }
            ThinRows {
                cell_m: hull_grid_m,
                ny,
                row_start,
                dy2,
            }
        });
        ViewColumns {
            y_in_world: *y_in_world,
            by_y,
            position,
            offsets,
            ys,
            rows,
        }
    }

    /// The views' common Y axis, world frame.
    pub(super) fn y_in_world(&self) -> &Vector3 {
        &self.y_in_world
    }

    /// The object-frame coordinate along `axis_in_world` (a view's X or Z) of every point,
    /// metres, in the columns' order (ascending y): `axis · (p − O_c)`, as
    /// `ObjectFrame::to_object` (nalgebra's `dot`: a·d = (a_x d_x + a_y d_y) + a_z d_z).
    pub(super) fn along(&self, axis_in_world: &Vector3) -> Vec<f64> {
        let [dx, dy, dz] = &self.offsets;
        let a = axis_in_world;
        dx.iter()
            .zip(dy)
            .zip(dz)
            .map(|((x, y), z)| a.x * x + a.y * y + a.z * z)
            .collect()
    }

    /// `axis · (p − O_c)` of the point at position `k`, as [`along`](Self::along).
    fn along_at(&self, axis_in_world: &Vector3, k: usize) -> f64 {
        let a = axis_in_world;
        a.x * self.offsets[0][k] + a.y * self.offsets[1][k] + a.z * self.offsets[2][k]
    }

    /// `concave_hull::thin_projection` of the view's projection (x = `xs` from
    /// [`along`](Self::along), y = the shared y), bit for bit: each occupied cell keeps its
    /// point nearest the centre (ties: smaller x, then y), each row of cells its leftmost and
    /// rightmost points, output in (y, x) order; every point, in input order, when the grid
    /// would be too large.
    ///
    /// With `hull_alpha_m` > 0 it then leaves out the interior points that cannot change the
    /// alpha shape of that radius ([`Lattice`]): `concave_hull::alpha_shape` of the result
    /// has the same boundary edges (the same directed segments, in another order), which is
    /// all the views use of it. `hull_alpha_m` = 0 leaves none out.
    pub(super) fn thin(&self, xs: &[f64], hull_alpha_m: f64) -> Vec<Xy> {
        let n = xs.len();
        let all = || {
            let mut out = vec![[0.0; 2]; n];
            for (k, &i) in self.by_y.iter().enumerate() {
                out[i as usize] = [xs[k], self.ys[k]];
            }
            out
        };
        let Some(rows) = &self.rows else {
            return all();
        };
        // `thin_projection`'s x extent, in another order than its (input order): that could
        // only change the sign of a zero extreme, which changes neither x − min (but for the
        // sign of a zero, whose cell and offset are the same) nor the grid.
        let (min, max) = extent(xs);
        let nx = ((max - min) / rows.cell_m).floor() + 1.0;
        if !(nx * rows.ny <= (4 * n + 4096) as f64) {
            return all();
        }
        let nx = nx as usize;
        let num_rows = rows.row_start.len() - 1;
        let grid = XCells {
            min,
            inv: 1.0 / rows.cell_m,
            last: nx - 1,
        };
        let lattice = Lattice::new(rows.cell_m, hull_alpha_m, nx, num_rows);
        let mut good = lattice.as_ref().map(|l| vec![false; l.cols * l.rows]);
        let cell_of = |x: f64| grid.cell(x).0;
        // Per cell of the current row: the kept point (index in the row), its d² and x, an empty
        // cell holding d² = ∞ (so that its first point, of finite d², always takes it); the
        // row's kept positions as bits (from the row's start).
        const EMPTY: (usize, f64, f64) = (usize::MAX, f64::INFINITY, f64::INFINITY);
        let mut best: Vec<(usize, f64, f64)> = vec![EMPTY; nx];
        let longest = rows.row_start.windows(2).map(|r| r[1] - r[0]).max();
        let mut marks = vec![0u64; longest.unwrap_or(0).div_ceil(64)];
        // A row keeps at most a point a cell and its two extremes: room for all at once.
        let most: usize = (rows.row_start.windows(2))
            .map(|r| (r[1] - r[0]).min(nx + 2))
            .sum();
        let mut out: Vec<Xy> = Vec::with_capacity(most);
        // The cell (ix, iy) of each point of `out`, when points may be left out.
        let mut cells: Vec<(u32, u32)> =
            Vec::with_capacity(if lattice.is_some() { most } else { 0 });
        for (iy, run) in rows.row_start.windows(2).enumerate() {
            let (start, end) = (run[0], run[1]);
            if start == end {
                continue;
            }
            // The row's points come in ascending y, then input order, so of two with equal x
            // (equal d² and x in a cell) the first has the smaller (x, y), or equal ones and
            // the earlier index: the strict comparisons below, and the first of the row's
            // smallest and largest x, keep the point that `thin_projection`'s keys (d², x, y),
            // (x, y) and (x, −y) keep.
            let row = &xs[start..end];
            let [(x_min, k_min), (x_max, k_max)] =
                grid.best_of_row(row, &rows.dy2[start..end], &mut best);
            for k in [k_min, k_max] {
                marks[k / 64] |= 1 << (k % 64);
            }
            // The row's occupied cells lie between the cells of its extremes (cells are
            // non-decreasing in x); an empty one's d² = ∞ is never below `max_d2`.
            let occupied = cell_of(x_min)..=cell_of(x_max);
            for cell in &best[occupied.clone()] {
                if cell.0 != usize::MAX {
                    let k = cell.0;
                    marks[k / 64] |= 1 << (k % 64);
                }
            }
            if let (Some(l), Some(good)) = (&lattice, &mut good)
                && iy % 2 == 0
            {
                for ix in occupied.clone().filter(|ix| ix % 2 == 0) {
                    if best[ix].1 < l.max_d2 {
                        good[(iy / 2) * l.cols + ix / 2] = true;
                    }
                }
            }
            best[occupied].fill(EMPTY);
            // The row's kept points in position order (ascending y, then input order).
            for (w, word) in marks
                .iter_mut()
                .enumerate()
                .take((end - start).div_ceil(64))
            {
                let mut bits = std::mem::take(word);
                while bits != 0 {
                    let k = start + w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    out.push([xs[k], self.ys[k]]);
                    if lattice.is_some() {
                        cells.push((cell_of(xs[k]) as u32, iy as u32));
                    }
                }
            }
        }
        if let (Some(l), Some(good)) = (&lattice, &good) {
            let inside = l.interior(good);
            let mut i = 0;
            out.retain(|_| {
                let (ix, iy) = cells[i];
                i += 1;
                !inside(ix as usize, iy as usize)
            });
        }
        // Already in y order; `thin_projection` sorts by (y, x) with `total_cmp`: order each
        // run of equal y (as numbers: −0 and +0 together) that way.
        let mut start = 0;
        while start < out.len() {
            let y = out[start][1];
            let end = start + out[start..].iter().take_while(|p| p[1] == y).count();
            if end - start > 1 {
                out[start..end]
                    .sort_unstable_by(|a, b| a[1].total_cmp(&b[1]).then(a[0].total_cmp(&b[0])));
            }
            start = end;
        }
        out
    }

    /// `ContactSums::new(zone, points_in_object, band_m)` bit for bit, from the view's x
    /// (`xs` from [`along`](Self::along)) and its Z axis (`z_in_world`; z is computed only for
    /// the contact points): the same slot of each point (the scanline n nearest its y, eq. 4),
    /// the same exclusive bands, and each slot's Σz added in input order.
    pub(super) fn contact_sums(
        &self,
        zone: &GraspableZone,
        xs: &[f64],
        z_in_world: &Vector3,
        band_m: f64,
    ) -> ContactSums {
        let mut s = ContactSums::empty(zone.scanlines.len());
        // A point's scanline is the one whose n is `GraspableZone::nearest_n` (eq. 4's
        // rounding), a non-decreasing function of y: each scanline's points are a run of the
        // columns.
        let n_of = |y: f64| zone.nearest_n(y);
        // The contact points of one side of one scanline as bits by input index, so that they
        // are summed in input order; the range of words set.
        let mut left = InputBits::new(xs.len());
        let mut right = InputBits::new(xs.len());
        for (slot, line) in zone.scanlines.iter().enumerate() {
            if !line.graspable {
                continue;
            }
            let n = line.n as f64;
            let lo = self.ys.partition_point(|&y| n_of(y) < n);
            let hi = lo + self.ys[lo..].partition_point(|&y| n_of(y) <= n);
            // The run's x and input indices as slices: no bounds checks in the loop.
            for (&x, &i) in xs[lo..hi].iter().zip(&self.by_y[lo..hi]) {
                let (to_left, to_right) = ((x - line.left).abs(), (x - line.right).abs());
                if to_left <= band_m && to_left < to_right {
                    left.insert(i);
                } else if to_right <= band_m && to_right < to_left {
                    right.insert(i);
                }
            }
            for (ids, num, sum) in [
                (&mut left, &mut s.num_left[slot], &mut s.sum_z_left[slot]),
                (&mut right, &mut s.num_right[slot], &mut s.sum_z_right[slot]),
            ] {
                ids.drain(|i| {
                    *num += 1;
                    *sum += self.along_at(z_in_world, self.position[i as usize] as usize);
                });
            }
        }
        s
    }
}

/// The x half of `thin_projection`'s grid in one view: cells of width 1 / `inv` from `min`,
/// `last + 1` of them, metres.
#[derive(Clone, Copy)]
struct XCells {
    min: f64,
    inv: f64,
    last: usize,
}

impl XCells {
    /// The cell of `x` (x ≥ `min`) and its offset from the cell's centre, cells, as
    /// `thin_projection` computes them: fx ≥ 0, so truncation is floor; through i64 (one
    /// instruction each way; the cell is below 2⁶³, so the offset's `ix as f64` is exact).
    #[inline(always)]
    fn cell(&self, x: f64) -> (usize, f64) {
        let fx = (x - self.min) * self.inv;
        let ix = ((fx as i64) as usize).min(self.last);
        (ix, fx - ix as i64 as f64 - 0.5)
    }

    /// Every cell's point of one row nearest its centre into `best` (its index in the row,
    /// d², x), x in `row` (not empty) and dy² in `dy2`; the row's smallest and largest x, each
    /// with the index of its first point (x compared as numbers). A loop of its
    /// own, indexed within the row's slices, so that it holds its values in registers and
    /// needs no bounds or overflow checks (callgrind: about a fifth fewer instructions than the
    /// same loop inlined in `thin`, indexed by position in the columns).
    #[inline(never)]
    fn best_of_row(
        &self,
        row: &[f64],
        dy2: &[f64],
        best: &mut [(usize, f64, f64)],
    ) -> [(f64, usize); 2] {
        let best = &mut best[..=self.last];
        let dy2 = &dy2[..row.len()];
        let (mut x_min, mut x_max) = ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0));
        #[allow(clippy::needless_range_loop)]
        for j in 0..row.len() {
            let x = row[j];
            let (ix, dx) = self.cell(x);
            let d2 = dx * dx + dy2[j];
            let cell = &mut best[ix];
            if d2 < cell.1 || (d2 == cell.1 && x < cell.2) {
                *cell = (j, d2, x);
            }
            // Strict: the first of equal extremes stays.
            if x < x_min.0 {
                x_min = (x, j);
            }
            if x > x_max.0 {
                x_max = (x, j);
            }
        }
        [x_min, x_max]
    }
}

/// The smallest and largest of `xs` (finite: `check_points`), as plain comparisons in any
/// order: four running extremes, so that two lanes go an instruction. The order can only
/// change the sign of a zero extreme (−0 and +0 compare equal).
fn extent(xs: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
    let chunks = xs.chunks_exact(4);
    let rest = chunks.remainder();
    for chunk in chunks {
        for j in 0..4 {
            lo[j] = if chunk[j] < lo[j] { chunk[j] } else { lo[j] };
            hi[j] = if chunk[j] > hi[j] { chunk[j] } else { hi[j] };
        }
    }
    for (j, &x) in rest.iter().enumerate() {
        lo[j] = if x < lo[j] { x } else { lo[j] };
        hi[j] = if x > hi[j] { x } else { hi[j] };
    }
    let lo = lo
        .into_iter()
        .fold(f64::INFINITY, |a, b| if b < a { b } else { a });
    let hi = hi
        .into_iter()
        .fold(f64::NEG_INFINITY, |a, b| if b > a { b } else { a });
    (lo, hi)
}

/// A set of point indices below a bound, as bits; taken out in ascending order.
struct InputBits {
    words: Vec<u64>,
    /// Words `lo..hi` may hold bits.
    lo: usize,
    hi: usize,
}

impl InputBits {
    /// The empty set of indices below `n`.
    fn new(n: usize) -> InputBits {
        InputBits {
            words: vec![0; n.div_ceil(64)],
            lo: usize::MAX,
            hi: 0,
        }
    }

    fn insert(&mut self, i: u32) {
        let w = i as usize / 64;
        self.words[w] |= 1 << (i % 64);
        self.lo = self.lo.min(w);
        self.hi = self.hi.max(w + 1);
    }

    /// Calls `f` on every index in ascending order and empties the set.
    fn drain(&mut self, mut f: impl FnMut(u32)) {
        for w in self.lo..self.hi {
            let mut bits = std::mem::take(&mut self.words[w]);
            while bits != 0 {
                f((w * 64) as u32 + bits.trailing_zeros());
                bits &= bits - 1;
            }
        }
        (self.lo, self.hi) = (usize::MAX, 0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::concave_hull::{alpha_shape, thin_projection};
    use crate::planner::graspable_zone::scan;
    use crate::planner::object_frame::ObjectFrame;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A noisy bottle-like cloud about a tilted axis, with exact duplicates and equal y
    /// (ties in every comparison the thinning makes), world frame.
    fn cloud(seed: u64) -> Vec<Point3> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pts: Vec<Point3> = (0..6000)
            .map(|_| {
                let h: f64 = rng.random_range(0.0..0.25);
                let r = 0.03 + 0.015 * (h * 20.0).sin();
                let a: f64 = rng.random_range(-1.8..1.8);
                Point3::new(r * a.cos() + 0.3, r * a.sin() - 0.1, h + 0.02 * a)
            })
            .collect();
        let copies: Vec<Point3> = pts.iter().step_by(97).copied().collect();
        pts.extend(copies);
        // Points on a grid: equal coordinates along the axis in many views.
        for i in 0..200 {
            pts.push(Point3::new(
                0.3 + 0.001 * (i % 7) as f64,
                -0.1,
                0.05 + 0.005 * (i / 7) as f64,
            ));
        }
        pts
    }

    /// Directed edges in a canonical order.
    fn sorted(edges: &[[Xy; 2]]) -> Vec<[Xy; 2]> {
        let mut e = edges.to_vec();
        e.sort_by(|p, q| p.partial_cmp(q).expect("finite"));
        e
    }

    #[test]
    fn thinning_and_contact_sums_match_the_single_view_functions_bit_for_bit() {
        for seed in 0..3 {
            let pts = cloud(seed);
            let n = pts.len() as f64;
            let centroid = Point3::from(pts.iter().map(|p| p.coords).sum::<Vector3>() / n);
            let axis = Vector3::new(0.05, -0.02, 1.0);
            for (cell, band) in [(0.005, 0.005), (0.002, 0.003), (0.0, 0.005), (1e-6, 0.005)] {
                let mut cols: Option<ViewColumns> = None;
                for k in 0..12 {
                    let a = k as f64 * 0.5;
                    let camera = centroid + Vector3::new(a.cos(), a.sin(), 0.3);
                    let frame = ObjectFrame::new(centroid, &axis, &camera, &Vector3::z())
                        .expect("camera off the axis");
                    let cols = cols.get_or_insert_with(|| {
                        ViewColumns::new(&pts, &frame.origin_in_world, &frame.y_in_world, cell)
                    });
                    assert_eq!(*cols.y_in_world(), frame.y_in_world);
                    let in_object: Vec<Point3> = pts.iter().map(|p| frame.to_object(p)).collect();
                    let xs = cols.along(&frame.x_in_world);
                    let projection: Vec<Xy> = in_object.iter().map(|p| [p.x, p.y]).collect();
                    let thinned = thin_projection(&projection, cell);
                    assert_eq!(
                        cols.thin(&xs, 0.0),
                        thinned,
                        "seed {seed} cell {cell} view {k}"
                    );
                    let Ok(hull) = alpha_shape(&thinned, 0.01) else {
                        continue;
                    };
                    // Without the interior points the lattice lets go: the same directed
                    // boundary edges.
                    let pruned = cols.thin(&xs, 0.01);
                    let fewer = alpha_shape(&pruned, 0.01).expect("the same area");
                    assert_eq!(sorted(&fewer.edges), sorted(&hull.edges));
                    if cell == 0.005 {
                        assert!(pruned.len() < thinned.len(), "seed {seed} view {k}");
                    }
                    let zone = scan(&hull.edges, 0.005, 0.085).expect("small");
                    assert!(zone.num_graspable() > 0);
                    assert_eq!(
                        cols.contact_sums(&zone, &xs, &frame.z_in_world, band),
                        ContactSums::new(&zone, &in_object, band),
                        "seed {seed} cell {cell} view {k}"
                    );
                }
            }
        }
    }
}
