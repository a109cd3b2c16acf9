//! Solids of revolution about the body Z axis from a radius profile, solid or
//! with a hollow open top (cup, wine-glass bowl, vase): triangle mesh for ray
//! casting, exact convex decomposition for physics, analytic volume.
//!
//! Written by hand: no crate turns a (z, r) profile into a closed mesh with a
//! tessellation bound and an exact convex split (parry's `convex_hull` would
//! fill the cup).

use std::f64::consts::PI;

use crate::geom::Point3;

mod collider;

pub use collider::FOOT_HEIGHT_M;
pub(crate) use collider::hull_volume;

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
mod tests;
