//! The finger contacts' normals kept honest (README, "Physics verdicts"): a
//! contact-modification hook of rapier's narrow phase for every pair with a finger collider.
//!
//! rapier builds the manifold of two overlapping convex shapes from GJK and EPA (parry's
//! `contact_manifold_pfm_pfm`), afresh whenever the pair moved more than its recycle
//! distance. For a finger pad pressed into an object piece, that normal now and then flips.
//! On a pad 1.8 mm inside the YCB soup can's hull the manifold turned for one step from the
//! face normal to one 80° away, its points at zero depth: the pad met no resistance, the
//! squeezing finger moved 2.6 mm further in, and the solver took five steps to push it out.
//! On a 2 mm wall piece a pad deeper than half the wall gets the normal of the wall's far
//! face and is pushed through. Such steps made most `invalid` trials of `physics_validation`:
//! at the step a trial first passed the 2 mm limit, the deepest pair's manifold showed no
//! penetration at all in 42 of the 66 traced.
//!
//! Two checks, each step, before the solver sees the manifold:
//! - **No flip.** A pair that touched in the step before keeps that step's normal when the
//!   new one turned by more than 60° ([`MAX_TURN_COS`]), as long as the shapes overlap along
//!   the old normal by at most [`KEEP_NORMAL_WITHIN_M`]: a pad that touched a piece on one
//!   side cannot be on its other side a step later without passing through it. Deeper than
//!   that the old side is no longer sure (the pad may be through a thin piece) and the new
//!   normal stands.
//! - **Consistent depth.** A manifold is consistent when the shapes' projections on its
//!   normal overlap by no more than its deepest point (plus [`SLACK_M`]): translating along
//!   the normal by that depth must separate them. An inconsistent one takes the direction of
//!   the least separating translation (the separating-axis computation of [`DepthCache`],
//!   the same as the penetration measure), unless that direction is itself a flip.
//!
//! A manifold given another normal is rebuilt with parry's own clipping of the two shapes'
//! support features toward it (`PolygonalFeature::contacts`, what `contact_manifold_pfm_pfm`
//! does with its normal), each point as deep as the clipping measures it. rapier does not
//! recycle a hooked pair's manifold (`IntegrationParameters::contact_recycling`), so the
//! checks see every step. Written here because a hook is the only way to correct a manifold
//! in rapier, and parry's other penetration query (`contact`) is the same EPA.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use rapier3d::parry::query::{ContactManifold, TrackedContact};
use rapier3d::parry::shape::PolygonalFeature;
use rapier3d::pipeline::{ContactModificationContext, ModifiableManifold};
use rapier3d::prelude::*;

use crate::geom::Vector3;
use crate::sim::depth::DepthCache;
use crate::sim::world::{from_vec, to_vec};

/// How much deeper than a manifold's deepest point the shapes may overlap along its normal
/// before the manifold counts as wrong, metres (the poses are `f32`).
const SLACK_M: f64 = 2.0e-4;

/// A normal that turns by more than this from the pair's normal of the step before (the
/// cosine of 60°) is a flip, not a motion.
const MAX_TURN_COS: f64 = 0.5;

/// The deepest overlap along the step-before normal at which a flip is still refused,
/// metres: the validity limit's default (`TrialParams::max_valid_penetration_m`). Measured
/// on `physics_validation` (seeds 2017 / 2018, `invalid` trials, with the rebuilt points
/// capped at the manifold's count, [`rebuild`]): 0.5 mm 40 / 39, 1 mm 32 / 41, 2 mm
/// 34 / 32, unbounded 41 / 57 (a pad squeezed between two wall pieces of the vase was held
/// to one normal 7–10 mm deep).
const KEEP_NORMAL_WITHIN_M: f64 = 0.002;

/// The hook. It checks the pairs of the colliders that carry
/// `ActiveHooks::MODIFY_SOLVER_CONTACTS` (the fingers', `Sim::insert_gripper`, when
/// `TrialParams::finger_normal_check` is on); the polytopes it places are cached per pose
/// as in the penetration measure. rapier asks a hook to be `Sync`, hence the mutexes (one
/// thread steps a world).
#[derive(Default)]
pub(super) struct ExactNormals {
    cache: Mutex<DepthCache>,
    /// Each checked pair's normal as the solver got it, world frame, with the step it was
    /// given in.
    normals: Mutex<HashMap<(ColliderHandle, ColliderHandle), (Vector3, u64)>>,
    /// The step being taken ([`ExactNormals::next_step`]).
    step: AtomicU64,
    /// Manifolds given another normal so far.
    rebuilt: AtomicU64,
}

impl ExactNormals {
    /// Call before each world step.
    pub(super) fn next_step(&self) {
        self.step.fetch_add(1, Ordering::Relaxed);
    }

    /// The polytope cache, shared with the penetration measure (`Sim::observe`).
    pub(super) fn cache_mut(&mut self) -> &mut DepthCache {
        self.cache.get_mut().unwrap_or_else(|e| e.into_inner())
    }

    /// Manifolds given another normal so far.
    pub(super) fn rebuilt(&self) -> u64 {
        self.rebuilt.load(Ordering::Relaxed)
    }
}

impl PhysicsHooks for ExactNormals {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let colliders = context.colliders;
        let (c1, c2) = (context.collider1, context.collider2);
        let step = self.step.load(Ordering::Relaxed);
        let Some(m) = context.rigid_mut() else {
            return;
        };
        if m.solver_contacts.is_empty() {
            return;
        }
        let mut normals = self.normals.lock().unwrap_or_else(|e| e.into_inner());
        let before = normals
            .get(&(c1, c2))
            .filter(|(_, s)| *s + 1 == step)
            .map(|(n, _)| *n);
        let normal = to_vec(*m.normal);
        let deepest = m
            .solver_contacts
            .iter()
            .map(|c| -(c.dist as f64))
            .fold(0.0, f64::max);
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        // A turn from the step-before normal is a flip only while the shapes overlap along
        // that normal by at most `KEEP_NORMAL_WITHIN_M` (asked only for a turn: most steps
        // of a steady grip have none).
        let flipped = |cache: &mut DepthCache, n: &Vector3| {
            before.filter(|b| {
                b.dot(n) < MAX_TURN_COS
                    && cache
                        .overlap_along(colliders, c1, c2, *b)
                        .is_some_and(|o| o <= KEEP_NORMAL_WITHIN_M)
            })
        };
        let axis = match flipped(&mut cache, &normal) {
            Some(b) => Some(b),
            None => match cache.overlap_along(colliders, c1, c2, normal) {
                Some(along) if along > deepest + SLACK_M => cache
                    .least_translation(colliders, c1, c2)
                    .map(|(_, axis)| flipped(&mut cache, &axis).unwrap_or(axis)),
                _ => None,
            },
        };
        drop(cache);
        let solved = match axis {
            Some(axis) if rebuild(colliders, c1, c2, axis, m) => {
                self.rebuilt.fetch_add(1, Ordering::Relaxed);
                axis
            }
            _ => normal,
        };
        normals.insert((c1, c2), (solved, step));
    }
}

/// Replaces the manifold's normal and solver contacts by those of the world-frame unit
/// `axis` (from `c1` toward `c2`): parry's contacts of the two shapes' support features
/// toward it, at most [`MAX_POINTS`] of them spread over the patch ([`spread`]). Capped
/// at the manifold's own point count instead, a one-point manifold rebuilt to one point
/// left the pad no twist friction: on `physics_validation` that cap gave 34 / 32 / 32
/// `invalid` trials (seeds 2017 / 2018 / 2019) and 304 / 320 / 314 successes, the spread
/// points 23 / 22 / 25 and 313 / 316 / 315. `false` (nothing changed) when the shapes
/// have no polygonal features or the clipping gives no point.
fn rebuild(
    colliders: &ColliderSet,
    c1: ColliderHandle,
    c2: ColliderHandle,
    axis: Vector3,
    m: &mut ModifiableManifold,
) -> bool {
    let (co1, co2) = (&colliders[c1], &colliders[c2]);
    let (Some((pfm1, r1)), Some((pfm2, r2))) = (
        co1.shape().as_polygonal_feature_map(),
        co2.shape().as_polygonal_feature_map(),
    ) else {
        return false;
    };
    if r1 != 0.0 || r2 != 0.0 {
        return false;
    }
    let (pos1, pos2) = (*co1.position(), *co2.position());
    let pos12 = pos1.inverse() * pos2;
    let n_world = from_vec(&axis);
    let n1 = pos1.rotation.inverse() * n_world;
    let n2 = pos2.rotation.inverse() * -n_world;
    let mut f1 = PolygonalFeature::default();
    let mut f2 = PolygonalFeature::default();
    pfm1.local_support_feature(n1, &mut f1);
    pfm2.local_support_feature(n2, &mut f2);
    let mut fresh: ContactManifold<(), ()> = ContactManifold::new();
    PolygonalFeature::contacts(
        &pos12,
        &pos12.inverse(),
        n1,
        n2,
        &f1,
        &f2,
        &mut fresh,
        false,
    );
    if fresh.points.is_empty() || m.manifold.points.is_empty() {
        return false;
    }
    let template = m.solver_contacts[0];
    let keep_ids: Vec<_> = m.solver_contacts.iter().map(|c| c.contact_id).collect();
    m.solver_contacts.clear();
    for (i, k) in spread(&fresh.points).into_iter().enumerate() {
        let pt = &fresh.points[k];
        let mut c = template;
        c.anchor1 = pos1 * pt.local_p1;
        c.anchor2 = pos2 * pt.local_p2;
        c.dist = pt.dist - co1.contact_skin() - co2.contact_skin();
        // The solver writes each contact's impulse back to the manifold point of its id
        // (its warm start): ids beyond the manifold's own contacts reuse them in turn.
        c.contact_id = keep_ids[i % keep_ids.len()];
        m.solver_contacts.push(c);
    }
    *m.normal = n_world;
    true
}

/// The most contact points the solver takes from one manifold (rapier's own cap in 3D).
const MAX_POINTS: usize = 4;

/// The indices of at most [`MAX_POINTS`] of `points`, spread over the contact patch as
/// rapier's own reduction does, so that the pads keep their twist friction: the deepest
/// point, the one farthest from it, the one farthest from the line of those two, and the
/// one farthest from the nearest of the three (positions on the first shape).
fn spread<D>(points: &[TrackedContact<D>]) -> Vec<usize> {
    if points.len() <= MAX_POINTS {
        return (0..points.len()).collect();
    }
    let p = |i: usize| to_vec(points[i].local_p1);
    let argmax = |score: &dyn Fn(usize) -> f64| {
        (0..points.len())
            .max_by(|&a, &b| score(a).total_cmp(&score(b)))
            .expect("more than MAX_POINTS points")
    };
    let a = argmax(&|i| -(points[i].dist as f64));
    let b = argmax(&|i| (p(i) - p(a)).norm());
    let ab = (p(b) - p(a))
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::zeros);
    let c = argmax(&|i| {
        let d = p(i) - p(a);
        (d - ab * d.dot(&ab)).norm()
    });
    let d = argmax(&|i| {
        [a, b, c]
            .iter()
            .map(|&k| (p(i) - p(k)).norm())
            .fold(f64::INFINITY, f64::min)
    });
    let mut chosen = Vec::with_capacity(MAX_POINTS);
    for k in [a, b, c, d] {
        if !chosen.contains(&k) {
            chosen.push(k);
        }
    }
    chosen
}

#[cfg(test)]
mod tests {
    use rapier3d::pipeline::ModifiableContacts;
    use rapier3d::prelude::*;

    use super::ExactNormals;
    use crate::geom::{Isometry3, Vector3};
    use crate::sim::TrialParams;
    use crate::sim::fixtures::box_object;
    use crate::sim::world::{Sim, from_vec, to_pose, to_vec};

    /// A box object on the table and a fixed 8 mm pad pressed 1.5 mm into its +x face, after
    /// one zero step has run the narrow phase: the world, the pair's colliders and its
    /// manifold as rapier built it.
    struct Pressed {
        sim: Sim,
        pair: (ColliderHandle, ColliderHandle),
        manifold: ContactManifold,
    }

    impl Pressed {
        fn new() -> Pressed {
            let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
            let mut sim =
                Sim::new(&object, &Isometry3::identity(), &TrialParams::default()).expect("valid");
            let pad_at = Isometry3::translation(0.03 + 0.004 - 0.0015, 0.0, 0.06);
            sim.world.insert(
                RigidBodyBuilder::fixed().pose(to_pose(&pad_at)),
                ColliderBuilder::cuboid(0.004, 0.01, 0.01),
            );
            sim.world.integration_parameters.dt = 0.0;
            sim.world.step();
            let pair = sim
                .world
                .narrow_phase
                .contact_pairs_with(sim.object_colliders[0])
                .find(|p| p.has_any_active_contact() && p.manifolds()[0].data.normal.z.abs() < 0.5)
                .expect("the pad presses the box's side");
            let (pair, manifold) = (
                (pair.collider1, pair.collider2),
                pair.manifolds()[0].clone(),
            );
            Pressed {
                sim,
                pair,
                manifold,
            }
        }

        /// rapier's own normal, world frame.
        fn face(&self) -> Vector3 {
            to_vec(self.manifold.data.normal)
        }

        /// Runs the hook on the manifold with its normal replaced by `normal` and its
        /// contacts at `dist`; returns the normal and the deepest contact the solver would
        /// get.
        fn hook(&self, hooks: &ExactNormals, normal: Vector, dist: f32) -> (Vector3, f64) {
            let mut contacts = self.manifold.data.solver_contacts.clone();
            for c in &mut contacts {
                c.dist = dist;
            }
            let (mut n, mut friction, mut restitution, mut user) = (normal, 1.0, 0.0, 0);
            let (c1, c2) = self.pair;
            let world = &self.sim.world;
            let mut ctx = ContactModificationContext {
                bodies: &world.bodies,
                colliders: &world.colliders,
                collider1: c1,
                collider2: c2,
                rigid_body1: world.colliders[c1].parent(),
                rigid_body2: world.colliders[c2].parent(),
                contacts: ModifiableContacts::Rigid(ModifiableManifold {
                    manifold: &self.manifold,
                    solver_contacts: &mut contacts,
                    normal: &mut n,
                    friction: &mut friction,
                    restitution: &mut restitution,
                    user_data: &mut user,
                }),
            };
            hooks.modify_solver_contacts(&mut ctx);
            let deepest = contacts
                .iter()
                .map(|c| -(c.dist as f64))
                .fold(0.0, f64::max);
            (to_vec(n), deepest)
        }
    }

    /// The soup-can failure in miniature: a manifold whose normal turned 80° away with its
    /// points at zero depth (what EPA returned for a pad 1.8 mm inside the YCB can's hull)
    /// gets the face normal and the 1.5 mm depth back.
    #[test]
    fn a_manifold_whose_normal_contradicts_the_overlap_is_rebuilt() {
        let p = Pressed::new();
        let face = p.face();
        assert!(
            face.x.abs() > 0.999,
            "rapier's own normal is the face's: {face:?}"
        );
        let wrong = Vector3::new(face.x * 0.17, 0.985, 0.0).normalize();
        let hooks = ExactNormals::default();
        let (n, deepest) = p.hook(&hooks, from_vec(&wrong), 0.0);
        assert!(n.dot(&face) > 0.9998, "normal {n:?}, face {face:?}");
        assert!((deepest - 0.0015).abs() < 1e-4, "deepest {deepest} m");
        assert_eq!(hooks.rebuilt(), 1);
        // rapier's own manifold is consistent and passes unchanged.
        hooks.next_step();
        let (n, deepest) = p.hook(&hooks, p.manifold.data.normal, -0.0015);
        assert!(n.dot(&face) > 0.99999 && (deepest - 0.0015).abs() < 1e-6);
        assert_eq!(hooks.rebuilt(), 1);
    }

    /// A normal reversed from the step before (the pad "through" the piece, which a
    /// projection overlap cannot tell: it is the same both ways) is refused while the shapes
    /// overlap by no more than 2 mm along the old one, and the old one is kept.
    #[test]
    fn a_flipped_normal_is_refused_for_the_one_of_the_step_before() {
        let p = Pressed::new();
        let (face, normal) = (p.face(), p.manifold.data.normal);
        let hooks = ExactNormals::default();
        hooks.next_step();
        p.hook(&hooks, normal, -0.0015);
        hooks.next_step();
        let (n, deepest) = p.hook(&hooks, -normal, -0.0015);
        assert!(n.dot(&face) > 0.9998, "normal {n:?}, face {face:?}");
        assert!((deepest - 0.0015).abs() < 1e-4, "deepest {deepest} m");
        assert_eq!(hooks.rebuilt(), 1);
        // Two steps later the old normal no longer counts: the new one stands.
        hooks.next_step();
        hooks.next_step();
        let (n, _) = p.hook(&hooks, -normal, -0.0015);
        assert!(n.dot(&face) < -0.9998);
    }
}
