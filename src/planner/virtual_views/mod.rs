//! Two cameras and virtual viewpoints (paper Sec. V, Figs. 16–27, eq. 7–10).
//!
//! [`plan_dual`] takes the head camera's and the hand camera's clouds (each carrying its
//! `world_from_camera`, the two rows of eq. 7) and:
//!
//! 1. filters each cloud on its own (step 1: range gate around its camera, voxel grid, table
//!    removal, object cluster; Fig. 18 b, e), both moved to the world frame (Fig. 18 c, f);
//! 2. fuses the two objects into the "big" partial cloud (Fig. 18 g), head points first;
//! 3. runs PCA once on the fused cloud (eq. 1–2): centroid O_c and principal axis Y;
//! 4. allocates virtual viewpoints about the axis from the hand camera q_θ0 to the head
//!    camera q_θ1, q_θi = q_θ0 + iΔθ (Sec. V.B, Fig. 19; [`virtual_viewpoints`]);
//! 5. at each viewpoint builds the virtual object frame of eq. (8) (the same construction as
//!    eq. 3 with the viewpoint in place of the camera: [`ObjectFrame::new`]), moves the fused
//!    cloud into it (Fig. 21) and runs steps 4–6 (hull, scanlines, XOY balance) for that
//!    view's best XOY candidate g_i: the grasp vector G = (g_1, …, g_n) (Fig. 24);
//! 6. takes ΔZ of eq. (9)–(10) of every g_i (Fig. 27) and returns the g_i with the **smallest**
//!    ΔZ as the final grasp (Sec. V.E.2), with one [`ViewReport`] per viewpoint in
//!    `Grasp::views`.
//!
//! That is `selection = "paper"`. Under the robust default (deviation from paper, README "Two
//! cameras and virtual viewpoints") g_i is each view's robust choice (`select::select_robust`:
//! table clearance, depth offset, preferences, among them the taper one of the two cameras),
//! the final grasp the passing view with the
//! smallest ΔZ (fewest missed preferences on a tie), and when no view plans, the hand camera's own
//! object points are planned as the single view does ([`plan_dual`] only).
//!
//! Steps 1–3 do not depend on the viewpoint and run once; steps 4–6 run per viewpoint, in
//! parallel (rayon), each view a pure function of the fused cloud and its angle, so the result
//! does not depend on the thread count.
//!
//! What the paper leaves open, and what we chose:
//! - *Which way round.* The viewpoints go from the hand camera to the head camera the short
//!   way about the axis (|θ1| ≤ π); exactly opposite cameras (θ1 = π) go the positive way
//!   (counter-clockwise about +Y).
//! - *The last viewpoint.* q_θ0 + iΔθ rarely lands on the head camera; we add the head
//!   camera's own angle θ1 as the last viewpoint when the grid misses it by more than
//!   1e-9 rad, so that both real cameras are always among the viewpoints.
//! - *Where a viewpoint sits.* Eq. (8) only uses the viewpoint's direction from the axis, so
//!   any point on that half-plane gives the same frame. We report the point whose distance
//!   from the axis and height along it are interpolated linearly in θ between the hand
//!   camera's and the head camera's: q_θ0 is the hand camera, q_θ1 the head camera.
//! - *Limits.* A view's best XOY candidate joins G only when its angle passes the step 6
//!   limit (`max_xoy_angle_rad`, risk 3); the final grasp is the member of G with the
//!   smallest ΔZ, and it is `no_grasp` (`unbalanced_xoz`, risk 4) when even that ΔZ is not
//!   below `max_xoz_dz_m`. Ties in ΔZ go to the smaller XOY angle, then the lower view index.
//! - Deviation from paper: each cloud's object is its Euclidean cluster nearest that
//!   camera's optical axis (step 1's clustering, README); the paper's scenes hold one object.
//!
//! The code: `viewpoints` allocates the viewpoints (Sec. V.B), `view` plans at one of them
//! (steps 4–6, Sec. V.C–D), `dual` is the pipeline around them ([`plan_dual`], [`plan_fused`]).
//!
//! [`ObjectFrame::new`]: crate::planner::object_frame::ObjectFrame::new
//! [`ViewReport`]: crate::planner::ViewReport
// `!(x > 0.0)` style tests are deliberate: they are also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod columns;
mod dual;
mod lattice;
mod order;
mod thin;
mod view;
mod viewpoints;

pub use dual::{DualPlanOutcome, plan_dual, plan_fused};
pub use thin::voxel_thin;
pub use view::VirtualView;
pub use viewpoints::{
    DEFAULT_STEP_DEG, ViewpointFailure, VirtualViewParams, VirtualViewpoint, virtual_viewpoints,
};
