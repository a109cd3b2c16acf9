//! The rapier world of one trial: a fixed table (top at z = 0), the object as one dynamic
//! body with a convex collider per part, stepping with the NaN check, and what the object
//! touches. The gripper is added by [`hand`](super::hand).
//!
//! rapier 0.36 works in glam `f32` ([`Pose`], [`Vector`]); the trial works in nalgebra `f64`
//! ([`crate::geom`]). [`to_pose`], [`from_pose`], [`to_vec`] and [`from_vec`] are the only
//! crossings.

use rapier3d::prelude::*;

use crate::geom::{Isometry3, UnitQuaternion, Vector3};
use crate::objects::ObjectModel;
use crate::sim::contacts::ExactNormals;
use crate::sim::depth::DepthCache;
use crate::sim::error::SimError;
use crate::sim::hand::{Grip, Hand};
use crate::sim::outcome::Phase;
use crate::sim::params::TrialParams;

/// A pose as rapier's `f32` [`Pose`] (rounded; the quaternion renormalised).
pub(super) fn to_pose(iso: &Isometry3) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// A rapier [`Pose`] as `f64`.
pub(super) fn from_pose(p: &Pose) -> Isometry3 {
    let t = p.translation;
    let q = p.rotation;
    Isometry3::from_parts(
        Vector3::new(t.x as f64, t.y as f64, t.z as f64).into(),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

/// A rapier [`Vector`] as `f64`.
pub(super) fn to_vec(v: Vector) -> Vector3 {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// An `f64` vector as a rapier [`Vector`].
pub(super) fn from_vec(v: &Vector3) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Penetration from which [`Sim::observe`] measures a pair exactly, metres (a quarter of the
/// validity limit's default). Below it a pair's depth is read from its manifold, capped by
/// the overlap along one axis of the two shapes.
const EXACT_FROM_M: f64 = 0.0005;

/// The world of one trial and what the trial has measured in it so far.
pub(super) struct Sim {
    pub(super) world: PhysicsWorld,
    pub(super) table_collider: ColliderHandle,
    /// The object's body.
    pub(super) object: RigidBodyHandle,
    /// Its colliders, one per convex part.
    pub(super) object_colliders: Vec<ColliderHandle>,
    /// Steps taken.
    pub(super) steps: u64,
    /// Simulated time, seconds.
    pub(super) time_s: f64,
    /// Deepest interpenetration of the object with anything so far, metres.
    pub(super) max_penetration_m: f64,
    /// Deepest interpenetration of a finger with the object so far, metres.
    pub(super) max_finger_penetration_m: f64,
    /// Deepest contact point of the solver's contact manifolds so far, metres (an
    /// over-estimate of the penetration for thin pieces, see [`Sim::observe`]).
    pub(super) max_contact_depth_m: f64,
    /// The phase of the step that saw `max_penetration_m` (`None` before any contact).
    pub(super) max_penetration_phase: Option<Phase>,
    /// Largest grip force of one finger on the object in one step so far, newtons.
    pub(super) peak_finger_force_n: f64,
    /// Largest mean grip force of one finger on the object over `force_window` steps,
    /// newtons.
    pub(super) max_finger_force_n: f64,
    /// Steps of the force mean (the settle window).
    pub(super) force_window: usize,
    /// The grip force of each finger in the last step, newtons.
    finger_force_now: [f64; 2],
    /// The last `force_window` per-step finger forces, newtons.
    recent_forces: std::collections::VecDeque<[f64; 2]>,
    /// Each finger body's velocity after the last observed step, world frame, m/s (the
    /// momentum balance of [`Sim::finger_loads`]).
    pub(super) finger_velocities: [Vector3; 2],
    /// Bodies besides the object and the table, with the name a NaN error gives them.
    pub(super) extra_bodies: Vec<(RigidBodyHandle, &'static str)>,
    /// Farthest any body's origin got from the world origin so far, metres.
    pub(super) max_body_distance_m: f64,
    /// Lowest any body's origin got so far, world z, metres.
    pub(super) min_body_z_m: f64,
    /// The finger contacts' normal check ([`ExactNormals`]), which also holds the colliders'
    /// polytopes for [`Sim::exact_depth`].
    pub(super) hooks: ExactNormals,
}

// Per-finger loops index parallel arrays at once.
#[allow(clippy::needless_range_loop)]
impl Sim {
    /// The world with the table and `object` placed at `world_from_body`, not yet stepped.
    ///
    /// # Errors
    /// [`SimError::InvalidObject`] for an object without parts or volume, or with a bad mass
    /// or friction.
    pub(super) fn new(
        object: &ObjectModel,
        world_from_body: &Isometry3,
        p: &TrialParams,
    ) -> Result<Sim, SimError> {
        let bad = |reason: String| SimError::InvalidObject {
            object: object.name.clone(),
            reason,
        };
        if object.convex_parts.is_empty() {
            return Err(bad("no convex parts".into()));
        }
        if !(object.mass_kg.is_finite() && object.mass_kg > 0.0) {
            return Err(bad(format!(
                "mass_kg must be positive, got {}",
                object.mass_kg
            )));
        }
        let friction = p.friction_override.unwrap_or(object.friction);
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(bad(format!(
                "friction must be finite and ≥ 0, got {friction}"
            )));
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        let ip = &mut world.integration_parameters;
        ip.dt = p.dt_s as f32;
        ip.num_solver_iterations = p.substeps;
        ip.length_unit = p.length_unit_m as f32;
        ip.contact_softness.natural_frequency = p.contact_natural_frequency_hz as f32;
        ip.normalized_prediction_distance = (p.prediction_distance_m / p.length_unit_m) as f32;
        // No CCD. rapier 0.36 sweeps every dynamic body that moves more than half its
        // thinnest collider's extent in a step against the fixed colliders (its automatic
        // tier, whatever `ccd_enabled` says), and builds each sweep from the collider's mass
        // properties, recomputed from the hull every time. One thin wall piece or V-HACD
        // sliver makes the object "fast" through most of the lift and the shake, and those
        // sweeps against the table cost about a tenth of a trial. Nothing here moves fast
        // enough to tunnel: the fastest body moves ~2 mm a step (shake, 0.5 m/s) and the
        // table is 10 cm thick, the speculative contacts (`prediction_distance`) catch the
        // rest (README, "Physics verdicts").
        ip.max_ccd_substeps = 0;

        // Table: top at z = 0.
        let (_, table_collider) = world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)),
            ColliderBuilder::cuboid(1.0, 1.0, 0.05)
                .friction(p.table_friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Min),
        );

        // Object: one body, one convex hull per part, mass split by volume. Each hull is
        // built about the mean of its points and placed there on the body: on a hull whose
        // points lie 0.1–0.2 m from its own origin (the upper pieces of a tall object in the
        // body frame), rapier's contact generation and parry's queries (GJK in f32) report
        // phantom contacts up to 18 mm deep with a finger beside the piece, and the solver
        // pushes on them (README, "Physics verdicts"); built about its centre, the same
        // hull gives none.
        let mut shapes = Vec::with_capacity(object.convex_parts.len());
        for (i, part) in object.convex_parts.iter().enumerate() {
            let centre =
                part.iter().fold(Vector3::zeros(), |s, q| s + q.coords) / part.len().max(1) as f64;
            let pts: Vec<Vector> = part
                .iter()
                .map(|q| from_vec(&(q.coords - centre)))
                .collect();
            if pts.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!("convex part {i} has a non-finite point")));
            }
            let shape = SharedShape::convex_hull(&pts).ok_or_else(|| {
                bad(format!(
                    "convex part {i} ({} points) is degenerate",
                    pts.len()
                ))
            })?;
            let volume = shape.mass_properties(1.0).mass();
            if volume.is_nan() || volume <= 0.0 {
                return Err(bad(format!("convex part {i} has no volume")));
            }
            shapes.push((shape, volume, centre));
        }
        let total_volume: f32 = shapes.iter().map(|(_, v, _)| *v).sum();
        let density = object.mass_kg as f32 / total_volume;
        let body = RigidBodyBuilder::dynamic()
            .pose(to_pose(world_from_body))
            .can_sleep(false)
            .build();
        let object_h = world.bodies.insert(body);
        let mut object_colliders = Vec::new();
        for (shape, _, centre) in shapes {
            let c = ColliderBuilder::new(shape)
                .translation(Vector::new(
                    centre.x as f32,
                    centre.y as f32,
                    centre.z as f32,
                ))
                .density(density)
                .friction(friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Min);
            object_colliders.push(world.insert_collider(c, Some(object_h)));
        }
        Ok(Sim {
            world,
            table_collider,
            object: object_h,
            object_colliders,
            steps: 0,
            time_s: 0.0,
            max_penetration_m: 0.0,
            max_finger_penetration_m: 0.0,
            max_contact_depth_m: 0.0,
            max_penetration_phase: None,
            peak_finger_force_n: 0.0,
            max_finger_force_n: 0.0,
            force_window: (p.settle_window_s / p.dt_s).round().max(1.0) as usize,
            finger_force_now: [0.0; 2],
            recent_forces: Default::default(),
            finger_velocities: [Vector3::zeros(); 2],
            extra_bodies: Vec::new(),
            max_body_distance_m: 0.0,
            min_body_z_m: f64::INFINITY,
            hooks: ExactNormals::default(),
        })
    }

    /// One physics step, then the NaN check of every body state (ours, and rapier's
    /// quarantine report).
    pub(super) fn step(&mut self, phase: Phase) -> Result<(), SimError> {
        self.hooks.next_step();
        self.world.step_with_events(&self.hooks, &());
        let non_finite = |body: &'static str| SimError::NonFinite {
            step: self.steps,
            phase,
            body,
        };
        // rapier 0.36 neutralises a non-finite body itself (resets and disables it, the
        // "quarantine"): that is a NaN for us too.
        let q = self.world.quarantine();
        if let Some(&h) = q.bodies().first() {
            let body = if h == self.object {
                "object"
            } else {
                self.extra_bodies
                    .iter()
                    .find(|(b, _)| *b == h)
                    .map_or("table", |(_, name)| *name)
            };
            return Err(non_finite(body));
        }
        if !q.colliders().is_empty() {
            return Err(non_finite("collider"));
        }
        let check = |b: &RigidBody| {
            b.position().translation.is_finite()
                && b.position().rotation.is_finite()
                && b.linvel().is_finite()
                && b.angvel().is_finite()
        };
        if !check(&self.world.bodies[self.object]) {
            return Err(non_finite("object"));
        }
        for &(h, name) in &self.extra_bodies {
            if !check(&self.world.bodies[h]) {
                return Err(non_finite(name));
            }
        }
        // Whether anything leaves the scene (README, "Soak").
        for h in std::iter::once(self.object).chain(self.extra_bodies.iter().map(|(h, _)| *h)) {
            let t = to_vec(self.world.bodies[h].position().translation);
            self.max_body_distance_m = self.max_body_distance_m.max(t.norm());
            self.min_body_z_m = self.min_body_z_m.min(t.z);
        }
        self.steps += 1;
        self.time_s = self.steps as f64 * self.world.integration_parameters.dt as f64;
        Ok(())
    }

    /// One control tick: send the mocap toward `world_from_palm` (if given), update the grip
    /// (if given), [`step`](Sim::step), then record the penetrations of the step.
    pub(super) fn tick(
        &mut self,
        hand: &Hand,
        phase: Phase,
        world_from_palm: Option<&Isometry3>,
        grip: Option<&mut Grip>,
    ) -> Result<(), SimError> {
        if let Some(target) = world_from_palm {
            self.drive_mocap(hand, target);
        }
        if let Some(grip) = grip {
            self.squeeze(hand, grip);
        }
        self.step(phase)?;
        self.observe(hand, phase);
        Ok(())
    }

    /// Every contact pair of an object collider, with the collider on the other side, in
    /// the narrow phase's order.
    fn object_contacts(&self) -> impl Iterator<Item = (&ContactPair, ColliderHandle)> {
        self.object_colliders.iter().flat_map(move |&oc| {
            self.world
                .narrow_phase
                .contact_pairs_with(oc)
                .map(move |pair| {
                    let other = if pair.collider1 == oc {
                        pair.collider2
                    } else {
                        pair.collider1
                    };
                    (pair, other)
                })
        })
    }

    /// What the gripper (palm or fingers) touches after this step, if anything: the
    /// `"object"` or the `"table"`. Touching means a contact point at distance ≤ 0 or an
    /// impulse this step (speculative contacts farther out do not count).
    pub(super) fn gripper_contact(&self, hand: &Hand) -> Option<&'static str> {
        let touches = |pair: &ContactPair| {
            pair.total_impulse_magnitude() > 0.0
                || pair
                    .manifolds()
                    .iter()
                    .any(|m| m.points.iter().any(|pt| pt.dist <= 0.0))
        };
        for (pair, other) in self.object_contacts() {
            if hand.colliders.contains(&other) && touches(pair) {
                return Some("object");
            }
        }
        for pair in self
            .world
            .narrow_phase
            .contact_pairs_with(self.table_collider)
        {
            let other = if pair.collider1 == self.table_collider {
                pair.collider2
            } else {
                pair.collider1
            };
            if hand.colliders.contains(&other) && touches(pair) {
                return Some("table");
            }
        }
        None
    }

    /// Whether each finger is in active contact with the object.
    pub(super) fn touching(&self, hand: &Hand) -> [bool; 2] {
        let mut t = [false; 2];
        for (pair, other) in self.object_contacts() {
            if !pair.has_any_active_contact() {
                continue;
            }
            for k in 0..2 {
                if hand.finger_colliders[k].contains(&other) {
                    t[k] = true;
                }
            }
        }
        t
    }

    /// Grip force of each finger on the object over the last step, newtons (see
    /// [`Sim::observe`]).
    pub(super) fn finger_forces(&self) -> [f64; 2] {
        self.finger_force_now
    }

    /// Records the deepest penetrations of this step (and its phase), the deepest contact
    /// point the solver saw, and the finger forces: per step (an impulse over one step, which
    /// a knock makes large) and the largest mean over the settle window (the grip).
    ///
    /// A finger's grip force is what it pushes the object with along its closing direction
    /// while it touches it (an active contact this step; 0 otherwise): its momentum balance
    /// along the joint axis ([`Sim::finger_loads`]). For a finger at a joint limit, whose
    /// force that balance does not see, it is the net normal contact force of the finger on
    /// the object instead (the vector sum over the pairs in contact, each pair's normal
    /// impulse over the step, along the closing direction; summing magnitudes would count a
    /// pad touching pieces with opposed normals several times). Those contact impulses are
    /// not used otherwise: in the shake they disagree with the object's momentum change by
    /// 15–35 N (README, "Physics verdicts").
    ///
    /// The penetration of a pair is its exact depth (the least translation that separates
    /// the two shapes, [`Sim::exact_depth`]) at the poses after the step. The contact
    /// manifold's own point depths are not used for it: for a thin convex piece met at an
    /// angle (the 2 mm wall wedges of a hollow revolution, the slivers of a V-HACD mesh) the
    /// clipped manifold points lie up to a pad's height beyond the face, 10–30 mm, while
    /// the shapes overlap by about a millimetre (README, "Physics verdicts"). That manifold
    /// figure is kept as `max_contact_depth_m`. The exact query runs for every pair the
    /// narrow phase holds, whatever its manifold says: rapier keeps a pair's manifold
    /// unchanged while the two colliders move less than its contact-recycle distance
    /// (`normalized_contact_recycle_distance` × `length_unit`, 5 mm here), so a manifold can
    /// show a millimetre less than the shapes overlap, or nothing at all. Gated on the
    /// manifold (deeper than 0.5 mm) the measure missed 12 of 560 trials over the 2 mm limit
    /// on `physics_validation` (README, "Physics verdicts"). It is exact from
    /// [`EXACT_FROM_M`] up; below, the smaller of the manifold's depth and an axis overlap.
    pub(super) fn observe(&mut self, hand: &Hand, phase: Phase) {
        let mut deepest = self.max_penetration_m;
        let mut deepest_finger = self.max_finger_penetration_m;
        let mut deepest_contact = self.max_contact_depth_m;
        let closing = self.closing_directions(hand);
        let mut contact_force = [0.0f64; 2];
        let mut touching = [false; 2];
        // The hook's cache: its polytopes are placed at the poses this step ended with, which
        // the next step's narrow phase starts from.
        let mut cache = std::mem::take(self.hooks.cache_mut());
        for (pair, other) in self.object_contacts() {
            let finger = hand
                .finger_colliders
                .iter()
                .position(|f| f.contains(&other));
            if let Some(k) = finger
                && pair.has_any_active_contact()
            {
                // `total_impulse` acts on collider2 along the normal from collider1.
                let on_object = if self.object_colliders.contains(&pair.collider2) {
                    pair.total_impulse()
                } else {
                    -pair.total_impulse()
                };
                contact_force[k] += to_vec(on_object).dot(&closing[k]) / hand.dt_s;
                touching[k] = true;
            }
            let manifold_depth = pair
                .manifolds()
                .iter()
                .flat_map(|m| m.points.iter())
                .map(|pt| -(pt.dist as f64))
                .fold(0.0, f64::max);
            deepest_contact = deepest_contact.max(manifold_depth);
            // Only a depth above the running maximum it would raise changes anything
            // (`deepest_finger` ≤ `deepest`: every finger depth raises both), and only one
            // above `EXACT_FROM_M` is worth its exact computation: below both, the query
            // stops at the first axis whose overlap is at most that (a bound on the depth),
            // and the depth is the smaller of that bound and the manifold's.
            let bound = if finger.is_some() {
                deepest_finger
            } else {
                deepest
            }
            .max(EXACT_FROM_M);
            let normal = pair
                .manifolds()
                .first()
                .map(|m| to_vec(m.data.normal))
                .filter(|n| (n.norm() - 1.0).abs() < 1e-3);
            let d = self.exact_depth(&mut cache, pair.collider1, pair.collider2, bound, normal);
            let depth = if d > bound { d } else { d.min(manifold_depth) };
            deepest = deepest.max(depth);
            if finger.is_some() {
                deepest_finger = deepest_finger.max(depth);
            }
        }
        *self.hooks.cache_mut() = cache;
        if deepest > self.max_penetration_m {
            self.max_penetration_phase = Some(phase);
        }
        self.max_penetration_m = deepest;
        self.max_finger_penetration_m = deepest_finger;
        self.max_contact_depth_m = deepest_contact;
        let loads = self.finger_loads(hand, &closing);
        let finger_force: [f64; 2] = std::array::from_fn(|k| {
            if touching[k] {
                loads[k].unwrap_or(contact_force[k]).max(0.0)
            } else {
                0.0
            }
        });
        self.finger_force_now = finger_force;
        self.peak_finger_force_n = self
            .peak_finger_force_n
            .max(finger_force[0])
            .max(finger_force[1]);
        self.recent_forces.push_back(finger_force);
        if self.recent_forces.len() > self.force_window {
            self.recent_forces.pop_front();
        }
        if self.recent_forces.len() == self.force_window {
            let n = self.force_window as f64;
            let (a, b) = self
                .recent_forces
                .iter()
                .fold((0.0, 0.0), |(a, b), f| (a + f[0], b + f[1]));
            self.max_finger_force_n = self.max_finger_force_n.max(a / n).max(b / n);
        }
    }

    /// Exact interpenetration depth of two colliders at their current poses, metres (0 when
    /// they do not overlap): the separating-axis depth of [`depth`](super::depth) (every
    /// collider of a trial is a convex polyhedron or a cuboid), parry's `contact` query for
    /// any other shape. The separating-axis depth is exact only above `enough`, and at most
    /// `enough` otherwise ([`DepthCache::depth`]).
    fn exact_depth(
        &self,
        cache: &mut DepthCache,
        a: ColliderHandle,
        b: ColliderHandle,
        enough: f64,
        hint: Option<Vector3>,
    ) -> f64 {
        if let Some((d, _)) = cache.depth(&self.world.colliders, a, b, enough, hint) {
            return d;
        }
        let (ca, cb) = (&self.world.colliders[a], &self.world.colliders[b]);
        match rapier3d::parry::query::contact(
            ca.position(),
            ca.shape(),
            cb.position(),
            cb.shape(),
            0.0,
        ) {
            Ok(Some(c)) => (-(c.dist as f64)).max(0.0),
            // Separated, or a shape pair parry cannot query: no overlap is known, so the
            // manifold decides.
            Ok(None) => 0.0,
            Err(_) => 0.0,
        }
    }
}
