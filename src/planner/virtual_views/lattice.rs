//! The lattice rule that leaves out of a view's thinned projection the interior points its
//! alpha shape cannot need (README "Two cameras and virtual viewpoints", speed); used by
//! `ViewColumns::thin`.

/// Relative margin on the alpha radius and the lattice's reach: far above the rounding of the
/// circumradii, the cell offsets and the grid (about 1e-15 relative), far below anything that
/// changes which points are left out in practice.
const LATTICE_MARGIN: f64 = 1e-6;

/// Which points of a view's thinned projection the alpha shape of radius α cannot need
/// (README "Two cameras and virtual viewpoints", speed).
///
/// Let P be the thinned points, Q ⊂ P those kept and r0 = α(1 − margin). If every disk of
/// radius at least r0 whose closure holds a left-out point holds a point of Q inside, the
/// Delaunay triangles of P and of Q with circumradius ≥ r0 are the same triangles (such a
/// triangle of either has a circumdisk empty of P: a left-out point on or in it would put a
/// point of Q inside), no left-out point is on the convex hull, and so the boundary edges of
/// the alpha shape (edges between a kept triangle and one of circumradius > α, or the outside)
/// are the same directed segments; every triangle of circumradius < r0 is kept in both.
///
/// The kept points that ensure it: the cells with even column and even row (ix, iy) form a
/// lattice of pitch 2h (h the grid's cell), whose centres come within h√2 of any point. A
/// lattice cell is *good* when its kept point lies within r0 − h√2 of the cell's centre, so
/// within r0 of any point that centre covers. A point in a cell off the lattice is left out
/// when every lattice cell within `reach` cells of its own is good and inside the grid: any
/// disk of radius r0 touching it has its centre within h√2 of such a lattice centre. Lattice
/// cells keep their points. Needs α > h√2 (default: h = 5 mm, α = 10 mm, reach 3 cells).
pub(super) struct Lattice {
    /// Half-width of the window of lattice cells a left-out point needs, cells.
    reach: usize,
    /// Largest squared distance of a good lattice cell's point from its centre, cells².
    pub(super) max_d2: f64,
    /// Lattice cells per lattice row and lattice rows.
    pub(super) cols: usize,
    pub(super) rows: usize,
    /// The grid's columns and rows, cells.
    nx: usize,
    ny: usize,
}

impl Lattice {
    /// The lattice of an `nx` × `ny` grid of `cell_m` for an alpha shape of `alpha_m`, metres;
    /// `None` when α ≤ h√2 (nothing can be left out this way).
    pub(super) fn new(cell_m: f64, alpha_m: f64, nx: usize, ny: usize) -> Option<Lattice> {
        let r0 = alpha_m * (1.0 - LATTICE_MARGIN);
        let cover = cell_m * std::f64::consts::SQRT_2;
        let slack = (r0 - cover) / cell_m * (1.0 - LATTICE_MARGIN);
        if !(slack > 0.0) {
            return None;
        }
        let reach = ((r0 + cover) / cell_m + 0.5 + LATTICE_MARGIN).floor();
        if !(reach < (nx.max(ny)) as f64) {
            return None;
        }
        Some(Lattice {
            reach: reach as usize,
            max_d2: slack * slack,
            cols: nx.div_ceil(2),
            rows: ny.div_ceil(2),
            nx,
            ny,
        })
    }

    /// Whether the point in cell (ix, iy) can be left out, given which lattice cells are
    /// good (`good[(iy / 2) · cols + ix / 2]` for even ix, iy).
    pub(super) fn interior(&self, good: &[bool]) -> impl Fn(usize, usize) -> bool {
        // Summed-area table of the good lattice cells: `sum[b · (cols + 1) + a]` counts those
        // in lattice columns < a and rows < b.
        let w = self.cols + 1;
        let mut sum = vec![0u32; w * (self.rows + 1)];
        for b in 0..self.rows {
            let mut row = 0;
            for a in 0..self.cols {
                row += u32::from(good[b * self.cols + a]);
                sum[(b + 1) * w + a + 1] = sum[b * w + a + 1] + row;
            }
        }
        let (reach, nx, ny) = (self.reach, self.nx, self.ny);
        move |ix, iy| {
            if (ix % 2 == 0 && iy % 2 == 0)
                || ix < reach
                || iy < reach
                || ix + reach >= nx
                || iy + reach >= ny
            {
                return false;
            }
            // Lattice columns a0..=a1 and rows b0..=b1 of the window.
            let (a0, a1) = ((ix - reach).div_ceil(2), (ix + reach) / 2);
            let (b0, b1) = ((iy - reach).div_ceil(2), (iy + reach) / 2);
            let count = (a1 + 1 - a0) * (b1 + 1 - b0);
            let found = sum[(b1 + 1) * w + a1 + 1] + sum[b0 * w + a0]
                - sum[b0 * w + a1 + 1]
                - sum[(b1 + 1) * w + a0];
            found as usize == count
        }
    }
}
