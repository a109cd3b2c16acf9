//! Running a reproduction: one job per (object, view), each a pure function of the config
//! and its indices (scan → plan by the object's route → physics), run under rayon and
//! sorted by (object, view) afterwards, so the rows do not depend on the thread count or on
//! how the jobs are split into shards ([`Shard`]).
//!
//! View `v` of object `o` takes the seed [`trial_seed`]`(seed, o, v)`: the fixed "paper
//! views" come first (their camera is fixed, the seed draws only the depth noise), then
//! the seeded views, whose camera is drawn from it too ([`viewpoint_for`]).

use std::time::Instant;

use rayon::prelude::*;

use crate::experiment::closed_loop::{ClosedLoopParams, plan_with_viewpoint_changes_from};
use crate::experiment::{ExperimentError, ScanRequest, trial_seed, viewpoint_for};
use crate::geom::{Isometry3, Point3};
use crate::objects::ObjectModel;
use crate::planner::{Grasp, PlanTrace, VirtualViewParams, plan_dual};
use crate::report::millis_since;
use crate::sensor::{
    NoiseModel, ObjectScan, RayScene, ScanParams, Scene, look_target, scan_object_in,
    splitmix64_finalize, viewpoint_on_sphere,
};
use crate::sim::{Gripper, run_trial};

use super::config::{PaperConfig, PaperKind, PlotKind, Strategy};
use super::error::PaperError;
use super::rows::{CurvePoint, Row, TimingRow};

/// A deterministic slice of a reproduction's jobs: job `j` (in (object, view) order)
/// belongs to shard `j mod count`. Written `I/N` on the command line, 0 ≤ I < N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("{text:?}: expected I/N, e.g. 0/4"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| format!("{text:?}: I is not a count"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("{text:?}: N is not a count"))?;
        if count == 0 || index >= count {
            return Err(format!("{text:?}: need 0 ≤ I < N"));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// One (object, view) to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Object index in the config.
    pub object_index: usize,
    /// View index: fixed views, then seeded ones.
    pub view_index: usize,
}

/// Every job of `cfg` in (object, view) order, or those of one shard.
pub fn jobs(cfg: &PaperConfig, shard: Option<Shard>) -> Vec<Job> {
    let all = (0..cfg.objects.len()).flat_map(|o| {
        (0..cfg.num_views(o)).map(move |v| Job {
            object_index: o,
            view_index: v,
        })
    });
    all.enumerate()
        .filter(|(j, _)| shard.is_none_or(|s| j % s.count == s.index))
        .map(|(_, job)| job)
        .collect()
}

/// Everything a run (or a shard of one) produced, sorted by (object, view).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PaperRun {
    /// `rows.csv`.
    pub rows: Vec<Row>,
    /// `curve.csv` (empty without a figure).
    pub curve: Vec<CurvePoint>,
    /// `timing.csv`.
    pub timing: Vec<TimingRow>,
}

/// The noise seed of a view, from its seed (the camera of a seeded view uses the seed
/// itself).
fn noise_seed(seed: u64) -> u64 {
    splitmix64_finalize(seed ^ 0x7061_7065_725f_6e73)
}

/// Plans one scanned view by the object's route (the config's `strategy`) and returns the
/// grasp, the single-view trace when there is one (Fig. 6 reads its candidates) and the
/// planning time, milliseconds:
/// - `single_view`: [`crate::planner::plan`] on the camera's cloud (Sec. II.B, steps 1–7);
/// - `viewpoint_change`: the closed loop of Sec. II.C ([`plan_with_viewpoint_changes_from`]:
///   view 0 is this job's scan): on a `no_grasp` the simulated camera moves by eq. (6),
///   scans and plans again, up to
///   [`ClosedLoopParams::default`]'s views; the grasp's `views` lists the real views;
/// - `virtual_views`: [`plan_dual`] on the head and hand clouds (Sec. V): both filtered,
///   fused, searched from virtual viewpoints, the smallest ΔZ; `views` feeds Fig. 27.
fn plan_route(
    req: &ScanRequest<'_>,
    scan: &ObjectScan,
    strategy: Strategy,
) -> Result<(Grasp, Option<PlanTrace>), ExperimentError> {
    let plan_err = |source| ExperimentError::Plan {
        object: req.object.name.clone(),
        viewpoint: req.viewpoint,
        source,
    };
    match (strategy, scan) {
        (Strategy::VirtualViews, ObjectScan::Dual(dual)) => {
            let out =
                plan_dual(&dual.head, &dual.hand, req.planner, req.views).map_err(plan_err)?;
            Ok((out.grasp, None))
        }
        (Strategy::ViewpointChange, ObjectScan::Single(_)) => {
            let run = plan_with_viewpoint_changes_from(req, &ClosedLoopParams::default(), scan)?;
            Ok((run.grasp, None))
        }
        _ => {
            let out = crate::planner::plan(scan.planning_cloud(), req.planner).map_err(plan_err)?;
            Ok((out.grasp, Some(out.trace)))
        }
    }
}

/// What one job gave.
struct JobOutput {
    row: Row,
    curve: Vec<CurvePoint>,
    timing: TimingRow,
}

struct Context<'a> {
    cfg: &'a PaperConfig,
    objects: &'a [ObjectModel],
    scenes: &'a [RayScene],
    gripper: &'a Gripper,
    noise: NoiseModel,
}

impl Context<'_> {
    fn camera(&self, job: Job, seed: u64) -> Result<(String, Point3), ExperimentError> {
        let spec = &self.cfg.objects[job.object_index];
        let target = look_target(&self.objects[job.object_index]);
        match spec.views.get(job.view_index) {
            Some(view) => Ok((
                view.name.clone(),
                viewpoint_on_sphere(
                    target,
                    view.distance_m,
                    view.azimuth_rad,
                    view.elevation_rad,
                ),
            )),
            None => Ok((
                "seeded".into(),
                viewpoint_for(seed, target, &self.cfg.viewpoints)?,
            )),
        }
    }

    fn run(&self, job: Job) -> Result<JobOutput, ExperimentError> {
        let cfg = self.cfg;
        let spec = &cfg.objects[job.object_index];
        let object = &self.objects[job.object_index];
        let seed = trial_seed(cfg.seed, job.object_index, job.view_index);
        let (view, camera_in_world) = self.camera(job, seed)?;
        let sensor = |source| ExperimentError::Sensor {
            object: object.name.clone(),
            viewpoint: job.view_index,
            source,
        };
        let t = Instant::now();
        let scan = scan_object_in(
            &self.scenes[job.object_index],
            object,
            &ScanParams {
                camera_in_world: Some(camera_in_world),
                rig: cfg.rig,
                noise: self.noise,
                seed: noise_seed(seed),
                ..ScanParams::default()
            },
        )
        .map_err(sensor)?;
        let scan_ms = millis_since(t);
        let cloud = scan.planning_cloud();
        let req = ScanRequest {
            object,
            scene: &self.scenes[job.object_index],
            viewpoint: job.view_index,
            camera_in_world,
            rig: cfg.rig,
            noise: self.noise,
            seed,
            planner: &spec.planner,
            views: &VirtualViewParams::default(),
        };
        let t = Instant::now();
        let (grasp, trace) = plan_route(&req, &scan, spec.strategy)?;
        // Timing: the median of repeated plans of the same clouds (wall time: timing.csv
        // only). The closed loop scans its later views, so it is timed once, those included.
        let repeats = if spec.strategy == Strategy::ViewpointChange {
            1
        } else {
            cfg.timing_repeats.max(1)
        };
        let mut times = vec![millis_since(t)];
        for _ in 1..repeats {
            let t = Instant::now();
            let _ = plan_route(&req, &scan, spec.strategy)?;
            times.push(millis_since(t));
        }
        times.sort_by(f64::total_cmp);
        let plan_ms = median_sorted(&times);
        let candidates = trace
            .as_ref()
            .map(|t| t.candidates.as_slice())
            .unwrap_or(&[]);
        let mut row = Row {
            object_index: job.object_index,
            object: spec.label.clone(),
            view_index: job.view_index,
            view,
            seed,
            strategy: spec.strategy,
            camera_x_m: camera_in_world.x,
            camera_y_m: camera_in_world.y,
            camera_z_m: camera_in_world.z,
            scanned_points: cloud.len(),
            points: 0,
            status: grasp.status,
            failure: String::new(),
            xoy_rad: None,
            xoz_mm: None,
            width_mm: None,
            height_mm: None,
            num_candidates: if grasp.views.is_empty() {
                candidates.len()
            } else {
                grasp.views.len()
            },
            physics_status: "not_run".into(),
            physics_success: false,
            slip_mm: None,
            slip_angle_rad: None,
        };
        row.set_grasp(&grasp);
        let mut trial_ms = 0.0;
        if cfg.physics {
            let t = Instant::now();
            let outcome = run_trial(
                object,
                &Isometry3::identity(),
                &grasp,
                self.gripper,
                &cfg.trial,
            )
            .map_err(|source| ExperimentError::Sim {
                object: object.name.clone(),
                viewpoint: job.view_index,
                source,
            })?;
            trial_ms = millis_since(t);
            row.set_physics(&outcome);
        }
        let curve = match cfg.plot {
            PlotKind::None => Vec::new(),
            PlotKind::XoyVsCandidate => candidates
                .iter()
                .map(|c| CurvePoint {
                    object_index: row.object_index,
                    object: row.object.clone(),
                    view_index: row.view_index,
                    view: row.view.clone(),
                    index: c.index,
                    theta_rad: None,
                    xoy_rad: Some(c.xoy_angle).filter(|v| v.is_finite()),
                    xoz_mm: Some(c.xoz_dz * 1e3).filter(|v| v.is_finite()),
                })
                .collect(),
            PlotKind::DzVsVirtualView => CurvePoint::from_views(&row, &grasp.views),
        };
        let timing = TimingRow {
            object_index: row.object_index,
            object: row.object.clone(),
            view_index: row.view_index,
            view: row.view.clone(),
            points: row.points,
            scan_ms,
            plan_ms,
            plan_repeats: repeats,
            trial_ms,
        };
        Ok(JobOutput { row, curve, timing })
    }
}

/// The median of sorted finite values (mean of the middle two for an even count); NaN
/// for none.
pub fn median_sorted(sorted: &[f64]) -> f64 {
    quantile_sorted(sorted, 0.5)
}

/// The `q`-quantile of sorted values by linear interpolation between order statistics
/// (Hyndman & Fan 1996 type 7, numpy's default); NaN for none.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// Runs the jobs of `cfg` (all, or one shard's) on the current rayon pool; `on_job_done` is
/// called once per finished job (a progress bar), from any thread.
///
/// # Errors
/// The first error in (object, view) order: an object or the gripper that does not load, a
/// sensor or planner input error, a simulation error (NaN). A failed grasp is a row.
pub fn run_paper(
    cfg: &PaperConfig,
    shard: Option<Shard>,
    on_job_done: &(dyn Fn() + Sync),
) -> Result<PaperRun, PaperError> {
    let gripper = Gripper::from_urdf(&cfg.gripper_urdf).map_err(ExperimentError::from)?;
    let objects: Vec<ObjectModel> = cfg
        .objects
        .iter()
        .map(|o| crate::objects::load_object(&o.file).map_err(ExperimentError::from))
        .collect::<Result<_, _>>()?;
    let scenes: Vec<RayScene> = objects
        .iter()
        .map(|o| {
            RayScene::new(&Scene::table_and_object(o.clone())).map_err(|source| {
                ExperimentError::Sensor {
                    object: o.name.clone(),
                    viewpoint: 0,
                    source,
                }
            })
        })
        .collect::<Result<_, _>>()?;
    let ctx = Context {
        cfg,
        objects: &objects,
        scenes: &scenes,
        gripper: &gripper,
        noise: if cfg.noise {
            NoiseModel::kinect()
        } else {
            NoiseModel::None
        },
    };
    let run_job = |&job: &Job| {
        let out = ctx.run(job);
        on_job_done();
        out
    };
    let all = jobs(cfg, shard);
    // A timing table runs its jobs one after the other, so that no job of ours competes
    // with the one being timed; the rows are the same either way.
    let outputs: Vec<Result<JobOutput, ExperimentError>> = if cfg.kind == PaperKind::Timing {
        all.iter().map(run_job).collect()
    } else {
        all.par_iter().map(run_job).collect()
    };
    let mut run = PaperRun::default();
    for out in outputs {
        let out = out?;
        run.rows.push(out.row);
        run.curve.extend(out.curve);
        run.timing.push(out.timing);
    }
    run.sort();
    Ok(run)
}

impl PaperRun {
    /// Sorts every table by (object, view[, index]): the order of one whole run.
    pub fn sort(&mut self) {
        self.rows.sort_by_key(|r| (r.object_index, r.view_index));
        self.curve
            .sort_by_key(|c| (c.object_index, c.view_index, c.index));
        self.timing.sort_by_key(|t| (t.object_index, t.view_index));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_parses_and_refuses_bad_text() {
        assert_eq!("1/3".parse::<Shard>(), Ok(Shard { index: 1, count: 3 }));
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(Shard { index: 2, count: 5 }.to_string(), "2/5");
    }

    #[test]
    fn quantiles_type_7_by_hand() {
        let v = [1.0, 2.0, 4.0, 8.0];
        // h = 3q: q = 0.25 → 0.75 → 1 + 0.75·1 = 1.75; q = 0.75 → 2.25 → 4 + 0.25·4 = 5.
        assert_eq!(quantile_sorted(&v, 0.25), 1.75);
        assert_eq!(median_sorted(&v), 3.0);
        assert_eq!(quantile_sorted(&v, 0.75), 5.0);
        assert_eq!(median_sorted(&[7.0]), 7.0);
        assert!(median_sorted(&[]).is_nan());
    }
}
