//! The fused cloud thinned once in 3-D for the robust selection's virtual views (README
//! "Two cameras and virtual viewpoints", speed).

use std::collections::HashMap;

use crate::geom::{Point3, Vector3};

/// Thins `points_in_world` on a cubic grid of edge `cell_m` whose axes are `axes_in_world`
/// (orthonormal: the fused cloud's eigenvectors) through `origin_in_world` (its centroid), so
/// the result moves with a rigid motion of the cloud: each occupied cell keeps the one point
/// nearest its centre (ties: the earlier point). The points come out in input order, so the
/// result is a pure function of the input. `cell_m` ≤ 0 (or NaN) returns every point.
///
/// Deviation from paper (robust selection only): Sec. V moves the whole fused cloud into
/// every virtual frame; each view's own 2-D thinning (`hull_grid_m`) keeps about one point
/// per cell of its projection anyway, so thinning once in 3-D at a cell no larger than that
/// removes work every view would repeat, at the cost of moving the silhouette (and the
/// contact means of eq. 9) by up to about half a cell.
pub fn voxel_thin(
    points_in_world: &[Point3],
    origin_in_world: &Point3,
    axes_in_world: &[Vector3; 3],
    cell_m: f64,
) -> Vec<Point3> {
    if !(cell_m > 0.0) {
        return points_in_world.to_vec();
    }
    let inv = 1.0 / cell_m;
    let mut best: HashMap<[i64; 3], (usize, f64)> = HashMap::with_capacity(points_in_world.len());
    for (i, p) in points_in_world.iter().enumerate() {
        let d = p - origin_in_world;
        let f = [
            axes_in_world[0].dot(&d) * inv,
            axes_in_world[1].dot(&d) * inv,
            axes_in_world[2].dot(&d) * inv,
        ];
        let key = [
            f[0].floor() as i64,
            f[1].floor() as i64,
            f[2].floor() as i64,
        ];
        let d2: f64 = (0..3)
            .map(|k| {
                let o = f[k] - key[k] as f64 - 0.5;
                o * o
            })
            .sum();
        best.entry(key)
            .and_modify(|b| {
                if d2 < b.1 {
                    *b = (i, d2);
                }
            })
            .or_insert((i, d2));
    }
    let mut kept: Vec<usize> = best.into_values().map(|(i, _)| i).collect();
    kept.sort_unstable();
    kept.into_iter().map(|i| points_in_world[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_point_per_cell_nearest_its_centre_in_input_order() {
        let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
        let o = Point3::origin();
        let pts = [
            Point3::new(0.0009, 0.0009, 0.0009), // cell (0,0,0), off centre
            Point3::new(0.0051, 0.0049, 0.0051), // cell (1,0,1)
            Point3::new(0.0025, 0.0025, 0.0025), // cell (0,0,0), its centre: kept
            Point3::new(0.0026, 0.0025, 0.0025), // same cell, farther
        ];
        let thin = voxel_thin(&pts, &o, &axes, 0.005);
        assert_eq!(thin, vec![pts[1], pts[2]]);
        assert_eq!(voxel_thin(&pts, &o, &axes, 0.0), pts.to_vec());
        // Reversed input: the same cells keep the same points.
        let rev: Vec<Point3> = pts.iter().rev().copied().collect();
        let mut a = voxel_thin(&rev, &o, &axes, 0.005);
        a.sort_by(|p, q| p.x.total_cmp(&q.x));
        assert_eq!(a, vec![pts[2], pts[1]]);
    }
}
