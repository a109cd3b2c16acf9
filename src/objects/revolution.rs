//! Solids of revolution about the body Z axis from a radius profile, solid or
//! with a hollow open top (cup, wine-glass bowl, vase): triangle mesh for ray
//! casting, exact convex decomposition for physics, analytic volume.
//!
//! Written by hand: no crate turns a (z, r) profile into a closed mesh with a
//! tessellation bound and an exact convex split (parry's `convex_hull` would
//! fill the cup).

use std::f64::consts::PI;

use crate::geom::Point3;

/// Largest distance from the tessellated surface to the analytic one,
/// metres (0.5 mm, README "Objects (`objects/*.toml`)").
pub const MAX_TESSELLATION_ERROR_M: f64 = 0.0005;

/// Fewest segments around a circle, whatever the radius.
pub const MIN_SEGMENTS: usize = 12;

/// Number of polygon sides so that the chord sagitta `r (1 − cos(π/N))` of a
/// circle of radius `radius_m` is at most `max_error_m` (both metres):
/// `N = ceil(π / acos(1 − e/r))`, rounded up to an even number (so that the
/// polygon is symmetric about x and y, and placing its bounding box at
/// x = y = 0 keeps the axis on the origin), at least [`MIN_SEGMENTS`].
pub fn segment_count(radius_m: f64, max_error_m: f64) -> usize {
    if radius_m <= max_error_m {
        return MIN_SEGMENTS;
    }
    let n = (PI / (1.0 - max_error_m / radius_m).acos()).ceil() as usize;
    (n + n % 2).max(MIN_SEGMENTS)
}

/// Ratio of the polygon's vertex radius to the circle's radius that gives the
/// regular N-gon the circle's area: `sqrt(2π / (N sin(2π/N)))`.
///
/// With it the mesh has exactly the analytic volume (each cross-section of
/// the polygon frustum has area πr², so the frustum volume formula holds),
/// and its largest distance to the circle, at the vertices (outside) or at the
/// edge midpoints (inside), is about 2/3 of the inscribed polygon's sagitta,
/// so the [`segment_count`] bound still holds.
/// Deviation from the brief's inscribed polygon: an inscribed 18-gon of a
/// water bottle loses 2 % of its volume; this one loses none.
pub fn area_preserving_scale(n: usize) -> f64 {
    let n_f = n as f64;
    (2.0 * PI / (n_f * (2.0 * PI / n_f).sin())).sqrt()
}

/// A validated solid of revolution about body Z, metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Revolution {
    /// Outer profile `(z_m, radius_m)`, z strictly increasing, radius > 0.
    pub profile: Vec<[f64; 2]>,
    /// Hollow with an open top: the cavity.
    pub cavity: Option<Cavity>,
}

/// The open-top cavity of a hollow solid of revolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cavity {
    /// Wall thickness, measured radially, metres (the inner radius is the
    /// outer radius minus this). Deviation: a radial, not normal, offset;
    /// on a wall sloped by α the normal thickness is t cos α.
    pub wall_thickness_m: f64,
    /// Height of the cavity floor, metres (profile z).
    pub floor_z_m: f64,
    /// Collider only: the thinnest a convex piece of the wall may be at its
    /// corners, metres (at most `wall_thickness_m`; the object file's
    /// `collision_min_wall_m`, default half the wall). Smaller: fewer, wider
    /// pieces, each with the real wall's volume ([`Revolution::convex_parts`]).
    pub collision_min_wall_m: f64,
}

impl Revolution {
    /// Outer radius at height `z_m` (linear between profile points; clamped).
    pub fn radius_at(&self, z_m: f64) -> f64 {
        interpolate(&self.profile, z_m)
    }

    /// Largest outer radius, metres.
    pub fn max_radius_m(&self) -> f64 {
        self.profile.iter().map(|p| p[1]).fold(0.0, f64::max)
    }

    /// Inner profile `(z, r_inner)` from the cavity floor to the top.
    pub fn inner_profile(&self) -> Option<Vec<[f64; 2]>> {
        let cavity = self.cavity?;
        let mut inner = vec![[
            cavity.floor_z_m,
            self.radius_at(cavity.floor_z_m) - cavity.wall_thickness_m,
        ]];
        for p in &self.profile {
            if p[0] > cavity.floor_z_m + 1e-12 {
                inner.push([p[0], p[1] - cavity.wall_thickness_m]);
            }
        }
        Some(inner)
    }

    /// Analytic volume, m³: sum of frustums π h (r₁² + r₁r₂ + r₂²)/3, minus the cavity.
    pub fn volume_m3(&self) -> f64 {
        let outer = profile_volume(&self.profile);
        match self.inner_profile() {
            Some(inner) => outer - profile_volume(&inner),
            None => outer,
        }
    }

    /// The boundary of the half cross-section in the (ρ, z) plane, ρ ≥ 0, as
    /// a polyline from the axis at the bottom to the axis at the top (solid)
    /// or at the cavity floor (hollow). The analytic surface is this polyline
    /// turned about Z; used to measure the tessellation error.
    pub fn boundary_rz(&self) -> Vec<[f64; 2]> {
        let z0 = self.profile[0][0];
        let mut out = vec![[0.0, z0]];
        out.extend(self.profile.iter().map(|p| [p[1], p[0]]));
        match self.inner_profile() {
            Some(inner) => {
                out.extend(inner.iter().rev().map(|p| [p[1], p[0]]));
                out.push([0.0, inner[0][0]]);
            }
            None => {
                let top = self.profile[self.profile.len() - 1][0];
                out.push([0.0, top]);
            }
        }
        out
    }

    /// Closed, outward-oriented triangle mesh with `n` segments around Z,
    /// vertices at the area-preserving radius ([`area_preserving_scale`]).
    pub fn mesh(&self, n: usize) -> (Vec<Point3>, Vec<[u32; 3]>) {
        let k = area_preserving_scale(n);
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        let outer: Vec<u32> = self
            .profile
            .iter()
            .map(|p| push_ring(&mut vertices, p[0], k * p[1], n))
            .collect();
        for w in outer.windows(2) {
            side(&mut triangles, w[0], w[1], n, false);
        }
        let bottom = push_point(&mut vertices, 0.0, 0.0, self.profile[0][0]);
        cap(&mut triangles, bottom, outer[0], n, false);
        let top_outer = outer[outer.len() - 1];
        match self.inner_profile() {
            None => {
                let top = push_point(
                    &mut vertices,
                    0.0,
                    0.0,
                    self.profile[self.profile.len() - 1][0],
                );
                cap(&mut triangles, top, top_outer, n, true);
            }
            Some(inner) => {
                let rings: Vec<u32> = inner
                    .iter()
                    .map(|p| push_ring(&mut vertices, p[0], k * p[1], n))
                    .collect();
                for w in rings.windows(2) {
                    side(&mut triangles, w[0], w[1], n, true);
                }
                // Rim: annulus between the outer and inner top rings, facing +Z.
                let inner_top = rings[rings.len() - 1];
                for j in 0..n as u32 {
                    let j1 = (j + 1) % n as u32;
                    let (o0, o1) = (top_outer + j, top_outer + j1);
                    let (i0, i1) = (inner_top + j, inner_top + j1);
                    triangles.push([o0, o1, i1]);
                    triangles.push([o0, i1, i0]);
                }
                let floor = push_point(&mut vertices, 0.0, 0.0, inner[0][0]);
                cap(&mut triangles, floor, rings[0], n, true);
            }
        }
        (vertices, triangles)
    }

    /// Convex decomposition with `n` segments around Z (the same polygons
    /// as [`Revolution::mesh`]), each piece a point set whose hull is the
    /// piece. The outer surface, what the fingers and the table touch, is the
    /// ray-casting mesh exactly.
    ///
    /// Solid part: consecutive frustums are merged while the profile stays
    /// concave (dr/dz non-increasing), so a convex solid is one piece and each
    /// piece is exactly its hull. Hollow wall ([`Revolution::wall_pieces`]):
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
fn concave_runs(profile: &[[f64; 2]]) -> Vec<(usize, usize)> {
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

fn interpolate(profile: &[[f64; 2]], z: f64) -> f64 {
    if z <= profile[0][0] {
        return profile[0][1];
    }
    for w in profile.windows(2) {
        if z <= w[1][0] {
            let s = (z - w[0][0]) / (w[1][0] - w[0][0]);
            return w[0][1] + s * (w[1][1] - w[0][1]);
        }
    }
    profile[profile.len() - 1][1]
}

fn profile_volume(profile: &[[f64; 2]]) -> f64 {
    profile
        .windows(2)
        .map(|w| {
            let (h, r1, r2) = (w[1][0] - w[0][0], w[0][1], w[1][1]);
            PI * h * (r1 * r1 + r1 * r2 + r2 * r2) / 3.0
        })
        .sum()
}

fn push_point(vertices: &mut Vec<Point3>, x: f64, y: f64, z: f64) -> u32 {
    vertices.push(Point3::new(x, y, z));
    (vertices.len() - 1) as u32
}

fn ring_points(out: &mut Vec<Point3>, z: f64, r: f64, n: usize) {
    for j in 0..n {
        let a = 2.0 * PI * j as f64 / n as f64;
        out.push(Point3::new(r * a.cos(), r * a.sin(), z));
    }
}

fn push_ring(vertices: &mut Vec<Point3>, z: f64, r: f64, n: usize) -> u32 {
    let first = vertices.len() as u32;
    ring_points(vertices, z, r, n);
    first
}

/// Quads between ring `a` (lower) and ring `b` (upper); normals away from
/// the axis, or towards it when `inward`.
fn side(triangles: &mut Vec<[u32; 3]>, a: u32, b: u32, n: usize, inward: bool) {
    for j in 0..n as u32 {
        let j1 = (j + 1) % n as u32;
        let (p, q, r, s) = (a + j, a + j1, b + j1, b + j);
        if inward {
            triangles.push([p, r, q]);
            triangles.push([p, s, r]);
        } else {
            triangles.push([p, q, r]);
            triangles.push([p, r, s]);
        }
    }
}

/// Fan from `centre` over `ring`, facing +Z when `up`, else −Z.
fn cap(triangles: &mut Vec<[u32; 3]>, centre: u32, ring: u32, n: usize, up: bool) {
    for j in 0..n as u32 {
        let j1 = (j + 1) % n as u32;
        if up {
            triangles.push([centre, ring + j, ring + j1]);
        } else {
            triangles.push([centre, ring + j1, ring + j]);
        }
    }
}

/// Distance in the (ρ, z) half-plane from `(rho, z)` to a polyline.
pub fn distance_to_polyline(polyline: &[[f64; 2]], rho: f64, z: f64) -> f64 {
    polyline
        .windows(2)
        .map(|w| {
            let (ax, az, bx, bz) = (w[0][0], w[0][1], w[1][0], w[1][1]);
            let (dx, dz) = (bx - ax, bz - az);
            let len2 = dx * dx + dz * dz;
            let s = if len2 > 0.0 {
                (((rho - ax) * dx + (z - az) * dz) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (px, pz) = (ax + s * dx, az + s * dz);
            ((rho - px).powi(2) + (z - pz).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Signed volume of a triangle mesh, m³ (positive when closed and outward).
pub fn signed_volume(vertices: &[Point3], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let (a, b, c) = (
                vertices[t[0] as usize],
                vertices[t[1] as usize],
                vertices[t[2] as usize],
            );
            a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
        })
        .sum()
}

/// Number of directed edges used a different number of times than their
/// reverse: 0 for a closed, consistently oriented mesh. An edge shared by 4
/// triangles (2 each way) passes: the YCB scans have a few such pinches where
/// a zero-length edge was welded; they change neither the signed volume nor
/// the inside/outside parity of a ray.
pub fn count_bad_edges(triangles: &[[u32; 3]]) -> usize {
    let mut edges: std::collections::HashMap<(u32, u32), usize> = std::collections::HashMap::new();
    for t in triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *edges.entry((a, b)).or_default() += 1;
        }
    }
    edges
        .iter()
        .filter(|&(&(a, b), &count)| edges.get(&(b, a)).copied().unwrap_or(0) != count)
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cup() -> Revolution {
        Revolution {
            profile: vec![[0.0, 0.03], [0.05, 0.036], [0.1, 0.0425]],
            cavity: Some(Cavity {
                wall_thickness_m: 0.003,
                floor_z_m: 0.005,
                collision_min_wall_m: 0.001,
            }),
        }
    }

    fn bottle() -> Revolution {
        Revolution {
            profile: vec![
                [0.0, 0.03],
                [0.003, 0.0325],
                [0.15, 0.0325],
                [0.18, 0.014],
                [0.21, 0.014],
            ],
            cavity: None,
        }
    }

    #[test]
    fn bad_edges_found_in_open_and_flipped_meshes() {
        let (_, t) = bottle().mesh(16);
        assert_eq!(count_bad_edges(&t), 0);
        let mut open = t.clone();
        open.pop();
        assert_eq!(count_bad_edges(&open), 3);
        let mut flipped = t.clone();
        flipped[0].swap(1, 2);
        assert!(count_bad_edges(&flipped) > 0);
    }

    #[test]
    fn segment_count_meets_sagitta_bound_and_is_minimal() {
        for r in [0.002, 0.01, 0.0325, 0.08, 0.3] {
            let n = segment_count(r, MAX_TESSELLATION_ERROR_M);
            let sagitta = |n: usize| r * (1.0 - (PI / n as f64).cos());
            assert!(
                sagitta(n) <= MAX_TESSELLATION_ERROR_M + 1e-15,
                "r {r} n {n}"
            );
            assert_eq!(n % 2, 0);
            if n > MIN_SEGMENTS {
                assert!(
                    sagitta(n - 2) > MAX_TESSELLATION_ERROR_M,
                    "r {r}: {n} is not the smallest even count"
                );
            }
        }
        // A 500 ml bottle, r = 32.5 mm: 18 sides.
        assert_eq!(segment_count(0.0325, 0.0005), 18);
    }

    #[test]
    fn area_preserving_polygon_has_circle_area_and_small_error() {
        for n in [12, 18, 20, 64] {
            let k = area_preserving_scale(n);
            let area = 0.5 * n as f64 * k * k * (2.0 * PI / n as f64).sin();
            assert!((area - PI).abs() < 1e-12);
            let worst = (k - 1.0).max(1.0 - k * (PI / n as f64).cos());
            assert!(worst <= 1.0 - (PI / n as f64).cos(), "n {n}");
        }
    }

    /// Checks the mesh of `shape`; returns its worst tessellation error, metres.
    fn check_mesh(shape: &Revolution) -> f64 {
        let n = segment_count(shape.max_radius_m(), MAX_TESSELLATION_ERROR_M);
        let (v, t) = shape.mesh(n);
        assert_eq!(count_bad_edges(&t), 0);
        let vol = signed_volume(&v, &t);
        let analytic = shape.volume_m3();
        assert!(vol > 0.0);
        assert!(
            (vol - analytic).abs() / analytic < 1e-9,
            "{vol} vs {analytic}"
        );
        // Tessellation error: vertices, edge midpoints and face centres.
        let boundary = shape.boundary_rz();
        let mut worst: f64 = 0.0;
        let mut measure = |p: Point3| {
            let d = distance_to_polyline(&boundary, p.x.hypot(p.y), p.z);
            worst = worst.max(d);
        };
        for tri in &t {
            let [a, b, c] = tri.map(|i| v[i as usize]);
            for p in [
                a,
                nalgebra::center(&a, &b),
                nalgebra::center(&b, &c),
                nalgebra::center(&c, &a),
            ] {
                measure(p);
            }
            measure(Point3::from((a.coords + b.coords + c.coords) / 3.0));
        }
        assert!(worst <= MAX_TESSELLATION_ERROR_M, "worst {worst}");
        worst
    }

    #[test]
    fn solid_bottle_mesh_closed_exact_volume_within_tolerance() {
        let worst = check_mesh(&bottle());
        // The measurement sees the faceting: a bottle-sized radius needs the
        // segment count that brings the error close to the bound. (Random
        // profiles with small radii can sit far below it: their count is
        // set by the minimum, so no lower bound is checked there.)
        assert!(
            worst > 0.3 * MAX_TESSELLATION_ERROR_M,
            "error suspiciously small: {worst}"
        );
    }

    #[test]
    fn hollow_cup_mesh_closed_exact_volume_within_tolerance() {
        let c = cup();
        check_mesh(&c);
        // Cavity volume: frustum from floor to top with inner radii.
        let inner = c.inner_profile().expect("hollow");
        assert_eq!(inner[0][0], 0.005);
        assert!((inner[0][1] - (0.03 + 0.1 * 0.006 - 0.003)).abs() < 1e-12);
    }

    #[test]
    fn the_base_stands_on_a_quadrilateral_spanning_the_rim() {
        // parry keeps 4 vertices of a support face: the pieces that meet the table must
        // put 4 of them around the rim, and no n-gon face may reach the table.
        for shape in [bottle(), cup()] {
            let n = 30;
            let parts = shape.convex_parts(n);
            let z0 = shape.profile[0][0];
            let on_table = |p: &Vec<Point3>| -> Vec<Point3> {
                p.iter()
                    .copied()
                    .filter(|q| (q.z - z0).abs() < 1e-12)
                    .collect()
            };
            let footprints: Vec<Vec<Point3>> = parts
                .iter()
                .map(on_table)
                .filter(|f| !f.is_empty())
                .collect();
            assert_eq!(
                footprints.len(),
                5,
                "the 5 feet and nothing else meet the table"
            );
            let square = footprints
                .iter()
                .find(|f| f.len() == 4)
                .expect("a quadrilateral foot");
            let mut quadrants: Vec<usize> = square
                .iter()
                .map(|q| {
                    ((q.y.atan2(q.x) + 2.0 * PI + 0.25 * PI) % (2.0 * PI) / (0.5 * PI)) as usize
                })
                .collect();
            quadrants.sort();
            assert_eq!(quadrants, vec![0, 1, 2, 3], "{square:?}");
            let r0 = area_preserving_scale(n) * shape.profile[0][1];
            assert!(square.iter().all(|q| (q.x.hypot(q.y) - r0).abs() < 1e-12));
        }
    }

    #[test]
    fn convex_runs_split_at_concave_kinks() {
        // Bottle: flare out (slope +), straight (0), shoulder (−), neck (0):
        // the slope rises at the neck, so two pieces.
        let runs = concave_runs(&bottle().profile);
        assert_eq!(runs, vec![(0, 3), (3, 4)]);
        // A cone is one piece.
        assert_eq!(concave_runs(&[[0.0, 0.02], [0.1, 0.01]]), vec![(0, 1)]);
    }

    #[test]
    fn cup_wall_pieces_are_few_keep_the_outer_surface_and_the_wall_volume() {
        let c = cup();
        let n = segment_count(c.max_radius_m(), MAX_TESSELLATION_ERROR_M);
        let k = area_preserving_scale(n);
        let parts = c.convex_parts(n);
        // Base (one frustum below the floor, then its 5 feet) + the wall in fewer sectors
        // than steps.
        let wall = &parts[6..];
        assert!(
            wall.len() >= 3 && wall.len() < n,
            "{} wall pieces, {n} steps",
            wall.len()
        );
        let t = 0.003;
        for piece in wall {
            // 4 inner corner points between 1 mm (the minimum) and 3 mm in; all the
            // other points on the outer polygon.
            let depth: Vec<f64> = piece
                .iter()
                .map(|p| k * c.radius_at(p.z) - p.x.hypot(p.y))
                .collect();
            let inner = depth.iter().filter(|&&d| d > 1e-9).count();
            assert_eq!(inner, 4, "{depth:?}");
            assert!(
                depth
                    .iter()
                    .all(|&d| d < 1e-12 || (d > k * 0.001 - 1e-9 && d <= k * t + 1e-9))
            );
        }
        // Together the pieces have the hollow cup's volume (the mass is split by volume).
        let total: f64 = parts.iter().map(|p| hull_volume(p)).sum();
        assert!(
            (total - c.volume_m3()).abs() / c.volume_m3() < 2e-3,
            "{total} vs {}",
            c.volume_m3()
        );
        // The cavity's axis is free.
        for z in [0.02, 0.06, 0.099] {
            let centre = Point3::new(0.0, 0.0, z);
            let covered = parts.iter().any(|p| {
                let mut q = p.clone();
                q.push(centre);
                (hull_volume(&q) - hull_volume(p)).abs() < 1e-12
            });
            assert!(!covered, "cavity axis at z = {z} inside a piece");
        }
        // A thinner minimum wall gives fewer, wider pieces.
        let thin = Revolution {
            cavity: Some(Cavity {
                collision_min_wall_m: 0.0005,
                ..c.cavity.expect("hollow")
            }),
            ..c.clone()
        };
        assert!(thin.convex_parts(n).len() < parts.len());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

        /// Any valid profile, solid or hollow: closed mesh, exact volume,
        /// tessellation within the bound.
        #[test]
        fn random_profiles_closed_exact_and_within_bound(
            radii in proptest::collection::vec(0.006f64..0.09, 2..8),
            steps in proptest::collection::vec(0.002f64..0.05, 8),
            hollow in proptest::bool::ANY,
        ) {
            let mut z = 0.0;
            let profile: Vec<[f64; 2]> = radii.iter().zip(&steps).map(|(&r, &dz)| { z += dz; [z, r] }).collect();
            let t = 0.002;
            let floor = profile[0][0] + t;
            let shape = Revolution {
                cavity: (hollow && floor < profile[profile.len() - 1][0]).then_some(Cavity { wall_thickness_m: t, floor_z_m: floor, collision_min_wall_m: t }),
                profile,
            };
            // Hollow shapes whose wall is thicker than the radius are rejected by validation.
            let valid = shape.inner_profile().is_none_or(|inner| inner.iter().all(|p| p[1] > 0.0));
            proptest::prop_assume!(valid);
            check_mesh(&shape);
        }
    }
}
