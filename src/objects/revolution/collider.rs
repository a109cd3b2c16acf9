//! The collider of a [`Revolution`]: its convex decomposition for physics (solid frustums,
//! thick wall pieces, the standing base's feet).

use std::f64::consts::PI;

use super::{Cavity, Revolution, area_preserving_scale, interpolate, ring_points, signed_volume};
use crate::geom::Point3;

impl Revolution {
    /// Convex decomposition with `n` segments around Z (the same polygons
    /// as [`Revolution::mesh`]), each piece a point set whose hull is the
    /// piece. The outer surface, what the fingers and the table touch, is the
    /// ray-casting mesh exactly.
    ///
    /// Solid part: consecutive frustums are merged while the profile stays
    /// concave (dr/dz non-increasing), so a convex solid is one piece and each
    /// piece is exactly its hull. Hollow wall ([`wall_pieces`]):
    /// a few thick pieces, each spanning several angular steps and profile
    /// segments, whose inner face is a flat chord instead of the curved
    /// cavity wall; the base below the cavity floor is solid.
    pub fn convex_parts(&self, n: usize) -> Vec<Vec<Point3>> {
        let k = area_preserving_scale(n);
        let mut parts = Vec::new();
        // The solid profile below the cavity floor, and the wall profile
        // above it.
        let (solid, wall) = match self.cavity {
            None => (self.profile.clone(), None),
            Some(c) => {
                let floor = [c.floor_z_m, self.radius_at(c.floor_z_m)];
                let mut below: Vec<[f64; 2]> = self
                    .profile
                    .iter()
                    .copied()
                    .filter(|p| p[0] < c.floor_z_m - 1e-12)
                    .collect();
                below.push(floor);
                let mut above = vec![floor];
                above.extend(
                    self.profile
                        .iter()
                        .copied()
                        .filter(|p| p[0] > c.floor_z_m + 1e-12),
                );
                (below, Some((above, c)))
            }
        };
        // The standing base: the bottom `FOOT_HEIGHT_M` as two quadrilateral prisms (below)
        // instead of the n-gon face of the first piece.
        let z0 = solid[0][0];
        let foot_top = z0 + FOOT_HEIGHT_M.min(0.5 * (solid[1][0] - z0));
        for (i, run) in concave_runs(&solid).into_iter().enumerate() {
            let mut pts = Vec::new();
            for (j, p) in solid[run.0..=run.1].iter().enumerate() {
                if i == 0 && j == 0 {
                    ring_points(&mut pts, foot_top, k * interpolate(&solid, foot_top), n);
                } else {
                    ring_points(&mut pts, p[0], k * p[1], n);
                }
            }
            parts.push(pts);
        }
        parts.extend(feet(&solid, z0, foot_top, n));
        if let Some((above, c)) = wall {
            parts.extend(wall_pieces(&above, &c, n));
        }
        parts
    }
}

/// Height of the standing base's feet, metres (1 mm; at most half the lowest profile
/// segment).
///
/// parry (0.31) gives a convex polyhedron's support face toward a contact with at most
/// its first 4 vertices (`ConvexPolyhedron::local_support_feature`), so an n-gon base
/// standing on the table touched it only along one quarter of its rim, and a tall bottle
/// on a narrow base rocked and fell over. The bottom millimetre is therefore cut into a
/// quadrilateral prism on the base polygon's vertices nearest 0°, 90°, 180° and 270°,
/// whose 4 contact points span the rim, and the 4 prisms between its sides and the rim
/// (see [`feet`]). Together they tile the slice exactly (same volume, same mass), and
/// the first piece above starts at their top, so its n-gon face never meets the table.
pub const FOOT_HEIGHT_M: f64 = 0.001;

/// The standing base from `z0` to `top` (see [`FOOT_HEIGHT_M`]): the quadrilateral
/// prism on the polygon vertices `j_q = round(q n / 4)`, q = 0..3, and for each side the
/// prism between it and the rim (vertices `j_q ..= j_{q+1}`).
fn feet(solid: &[[f64; 2]], z0: f64, top: f64, n: usize) -> Vec<Vec<Point3>> {
    let k = area_preserving_scale(n);
    let vertex = |j: usize, z: f64| {
        let a = 2.0 * PI * (j % n) as f64 / n as f64;
        let r = k * interpolate(solid, z);
        Point3::new(r * a.cos(), r * a.sin(), z)
    };
    let corner = |q: usize| (q * n + 2) / 4;
    let prism = |js: &mut dyn Iterator<Item = usize>| {
        let js: Vec<usize> = js.collect();
        let mut pts = Vec::with_capacity(2 * js.len());
        for z in [z0, top] {
            pts.extend(js.iter().map(|&j| vertex(j, z)));
        }
        pts
    };
    let mut out = vec![prism(&mut (0..4).map(corner))];
    for q in 0..4 {
        out.push(prism(&mut (corner(q)..=corner(q + 1))));
    }
    out
}

/// The hollow wall above the cavity floor (`above`: outer profile from the
/// floor to the rim) as few thick convex pieces, `n` segments around Z.
///
/// Inside each concave run of the outer profile (so the outer face stays
/// convex), z ranges of consecutive segments, each cut into angular sectors
/// of whole steps. A piece is the hull of the outer polygon points of its
/// sector at every profile height of its range (so its outer face is the
/// ray-casting polygon exactly) and of 4 inner points at its corners (sector
/// edges × range ends), `u` in from the outer surface: its inner face is the
/// flat trapezoid between them, so the piece is `u` thick at its corners and
/// thicker between them, where its flat face cuts across the curved cavity.
/// `u` is chosen (bisection) so that the piece has the volume of the real
/// wall it stands for: the body's mass is split over the pieces by volume,
/// so the mass stays where the real wall has it. A range grows, and then
/// its sectors widen, while that `u` stays at least
/// `collision_min_wall_m`: the wider the piece, the thinner its corners.
/// At least 3 sectors (each under 180°, so convex).
fn wall_pieces(above: &[[f64; 2]], c: &Cavity, n: usize) -> Vec<Vec<Point3>> {
    let k = area_preserving_scale(n);
    let t = c.wall_thickness_m;
    let u_min = c.collision_min_wall_m.min(t);
    let angle = |j: usize| 2.0 * PI * j as f64 / n as f64;
    let at =
        |r: f64, j: usize, z: f64| Point3::new(k * r * angle(j).cos(), k * r * angle(j).sin(), z);
    // The piece over profile points a..=b and steps j0..=j1, corners `u` thick.
    let piece = |a: usize, b: usize, j0: usize, j1: usize, u: f64| {
        let mut pts = Vec::new();
        for p in &above[a..=b] {
            for j in j0..=j1 {
                pts.push(at(p[1], j, p[0]));
            }
        }
        for p in [above[a], above[b]] {
            for j in [j0, j1] {
                pts.push(at(p[1] - u, j, p[0]));
            }
        }
        pts
    };
    // The real wall over the same points and steps: one exact wedge per
    // segment and step (their volumes add up).
    let real = |a: usize, b: usize, j0: usize, j1: usize| -> f64 {
        (a..b)
            .flat_map(|i| (j0..j1).map(move |j| (i, j)))
            .map(|(i, j)| hull_volume(&piece(i, i + 1, j, j + 1, t)))
            .sum()
    };
    // Corner thickness giving the piece the real wall's volume, if at least `u_min`.
    let matched = |a: usize, b: usize, j0: usize, j1: usize| -> Option<f64> {
        let target = real(a, b, j0, j1);
        if hull_volume(&piece(a, b, j0, j1, u_min)) > target {
            return None;
        }
        let (mut lo, mut hi) = (u_min, t);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if hull_volume(&piece(a, b, j0, j1, mid)) > target {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(lo)
    };
    let sector_edges =
        |sectors: usize| -> Vec<usize> { (0..=sectors).map(|i| i * n / sectors).collect() };
    let mut pieces = Vec::new();
    for run in concave_runs(above) {
        let mut a = run.0;
        while a < run.1 {
            let mut b = a + 1;
            while b < run.1 && matched(a, b + 1, 0, 1).is_some() {
                b += 1;
            }
            // The fewest sectors (at least 3) whose every piece keeps `u_min`.
            let cut = (3..=n)
                .find_map(|s| {
                    let edges = sector_edges(s);
                    edges
                        .windows(2)
                        .map(|e| matched(a, b, e[0], e[1]).map(|u| (e[0], e[1], u)))
                        .collect::<Option<Vec<_>>>()
                })
                .unwrap_or_else(|| (0..n).map(|j| (j, j + 1, t)).collect());
            for (j0, j1, u) in cut {
                pieces.push(piece(a, b, j0, j1, u));
            }
            a = b;
        }
    }
    pieces
}

/// Volume of the convex hull of `points`, m³ (0 for a degenerate set).
pub(crate) fn hull_volume(points: &[Point3]) -> f64 {
    let pts: Vec<parry3d::math::Vector> = points
        .iter()
        .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    match parry3d::transformation::try_convex_hull(&pts) {
        Ok((v, t)) => {
            let v: Vec<Point3> = v
                .iter()
                .map(|p| Point3::new(p.x as f64, p.y as f64, p.z as f64))
                .collect();
            signed_volume(&v, &t)
        }
        Err(_) => 0.0,
    }
}

/// Index ranges `(first, last)` of profile points such that each range's
/// segments have non-increasing slope dr/dz: its solid is convex.
pub(super) fn concave_runs(profile: &[[f64; 2]]) -> Vec<(usize, usize)> {
    let slope =
        |i: usize| (profile[i + 1][1] - profile[i][1]) / (profile[i + 1][0] - profile[i][0]);
    let mut runs = Vec::new();
    let mut start = 0;
    for i in 1..profile.len().saturating_sub(1) {
        if slope(i) > slope(i - 1) + 1e-9 {
            runs.push((start, i));
            start = i;
        }
    }
    if profile.len() >= 2 {
        runs.push((start, profile.len() - 1));
    }
    runs
}
