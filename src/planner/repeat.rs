//! [`plan_repeated`]: the whole plan run several times in one process, for timing from
//! the command line (`pcagrasp plan --repeat N`). The criterion benchmarks
//! (`benches/plan_scene.rs`) are the measurement of record; this is what a user can check
//! on their own cloud.

use super::error::PlanError;
use super::params::PlannerParams;
use super::pipeline::plan;
use super::trace::PlanOutcome;
use crate::cloud::Cloud;

/// Wall times of one stage over the warm runs, milliseconds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StageTiming {
    /// Stage name (as in the grasp's `stages`).
    pub name: String,
    /// The stage's time in the cold (first) run.
    pub millis_cold: f64,
    /// Median over the warm runs (the mean of the middle two for an even count).
    pub millis_median: f64,
    /// Fastest warm run.
    pub millis_min: f64,
    /// Slowest warm run.
    pub millis_max: f64,
}

/// Timing of [`plan_repeated`], milliseconds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RepeatTiming {
    /// Warm runs (after the cold one).
    pub num_warm: usize,
    /// Whether every warm run gave the cold run's grasp (wall times aside).
    pub identical: bool,
    /// The whole plan (filtering included), first call in the process.
    pub millis_cold: f64,
    /// Median of the warm runs' `millis`.
    pub millis_median: f64,
    /// Fastest warm run.
    pub millis_min: f64,
    /// Slowest warm run.
    pub millis_max: f64,
    /// Per stage, in pipeline order.
    pub stages: Vec<StageTiming>,
}

impl RepeatTiming {
    /// The grasp JSON of a repeated plan (`pcagrasp plan --repeat N`): `millis` is the
    /// warm median, `millis_cold`, `millis_min`, `millis_max` and `repeat` (the warm-run
    /// count) are added, and each stage's `millis` is its warm median with `millis_min`,
    /// `millis_max` and `millis_cold` beside it. Extra fields only (grasp-json.md).
    pub fn grasp_json(&self, grasp: &super::Grasp) -> serde_json::Value {
        let mut v = serde_json::to_value(grasp).expect("a grasp serialises");
        if let Some(obj) = v.as_object_mut() {
            obj.insert("millis".into(), self.millis_median.into());
            obj.insert("millis_cold".into(), self.millis_cold.into());
            obj.insert("millis_min".into(), self.millis_min.into());
            obj.insert("millis_max".into(), self.millis_max.into());
            obj.insert("repeat".into(), self.num_warm.into());
            if let Some(stages) = obj.get_mut("stages").and_then(|s| s.as_array_mut()) {
                for (stage, timing) in stages.iter_mut().zip(&self.stages) {
                    if let Some(stage) = stage.as_object_mut() {
                        stage.insert("millis".into(), timing.millis_median.into());
                        stage.insert("millis_min".into(), timing.millis_min.into());
                        stage.insert("millis_max".into(), timing.millis_max.into());
                        stage.insert("millis_cold".into(), timing.millis_cold.into());
                    }
                }
            }
        }
        v
    }
}

/// Median of `v` (sorted here; the mean of the middle two for an even length); NaN if empty.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Plans `cloud` once (cold: the first call pays allocation and page faults), then
/// `num_warm` more times, and returns the last outcome with the timing. Every run plans
/// the same input, so every run should give the same grasp: [`RepeatTiming::identical`]
/// says whether they did (timing fields aside).
///
/// # Errors
/// As [`plan`].
pub fn plan_repeated(
    cloud: &Cloud,
    params: &PlannerParams,
    num_warm: usize,
) -> Result<(PlanOutcome, RepeatTiming), PlanError> {
    let cold = plan(cloud, params)?;
    // Only the times of the warm runs are kept, not their outcomes: holding N
    // outcomes (each with its filtered clouds) would make every run allocate
    // fresh memory, i.e. page faults a warm run in a planner process never has.
    let mut totals: Vec<f64> = Vec::with_capacity(num_warm);
    let mut stage_millis: Vec<Vec<f64>> =
        vec![Vec::with_capacity(num_warm); cold.grasp.stages.len()];
    let mut identical = true;
    let mut last = None;
    for _ in 0..num_warm {
        let run = plan(cloud, params)?;
        identical &= same_grasp(&run, &cold);
        totals.push(run.grasp.millis);
        for ((v, stage), reference) in stage_millis
            .iter_mut()
            .zip(&run.grasp.stages)
            .zip(&cold.grasp.stages)
        {
            if stage.name == reference.name {
                v.push(stage.millis);
            }
        }
        last = Some(run);
    }
    let stats = |mut v: Vec<f64>| {
        let min = v.iter().copied().fold(f64::INFINITY, f64::min);
        let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (median(&mut v), min, max)
    };
    let (millis_median, millis_min, millis_max) = stats(totals);
    let stages = cold
        .grasp
        .stages
        .iter()
        .zip(stage_millis)
        .map(|(stage, v)| {
            let (millis_median, millis_min, millis_max) = stats(v);
            StageTiming {
                name: stage.name.clone(),
                millis_cold: stage.millis,
                millis_median,
                millis_min,
                millis_max,
            }
        })
        .collect();
    let timing = RepeatTiming {
        num_warm,
        identical,
        millis_cold: cold.grasp.millis,
        millis_median,
        millis_min,
        millis_max,
        stages,
    };
    Ok((last.unwrap_or(cold), timing))
}

/// Whether two outcomes carry the same grasp, wall times aside.
fn same_grasp(a: &PlanOutcome, b: &PlanOutcome) -> bool {
    let untimed = |o: &PlanOutcome| {
        let mut g = o.grasp.clone();
        g.millis = 0.0;
        for s in &mut g.stages {
            s.millis = 0.0;
        }
        g
    };
    untimed(a) == untimed(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::synthetic::{bottle_profile, revolved_view, table_patch};
    use crate::geom::{Isometry3, Point3, Vector3};

    #[test]
    fn medians() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn repeated_plans_agree_and_time_every_stage() {
        let camera = Point3::new(0.6, 0.1, 0.35);
        let mut points = revolved_view(&bottle_profile(), &camera, 0.004, 0.0005, 1);
        points.extend(table_patch(0.5, 0.006, 0.0005, 2));
        let world_from_camera =
            Isometry3::face_towards(&camera, &Point3::new(0.0, 0.0, 0.1), &-Vector3::z());
        let cloud = Cloud::in_world(points, world_from_camera);
        let params = PlannerParams::default();
        let (out, t) = plan_repeated(&cloud, &params, 3).expect("valid input");
        let once = plan(&cloud, &params).expect("valid input");
        assert!(same_grasp(&out, &once));
        assert_eq!(t.num_warm, 3);
        assert!(t.identical);
        assert_eq!(t.stages.len(), once.grasp.stages.len());
        for (s, r) in t.stages.iter().zip(&once.grasp.stages) {
            assert_eq!(s.name, r.name);
            assert!(s.millis_min <= s.millis_median && s.millis_median <= s.millis_max);
        }
        assert!(t.millis_min <= t.millis_median && t.millis_median <= t.millis_max);
        assert!(t.millis_cold > 0.0);
        let json = t.grasp_json(&out.grasp);
        assert_eq!(json["millis"], t.millis_median);
        assert_eq!(json["millis_cold"], t.millis_cold);
        assert_eq!(json["repeat"], 3);
        assert_eq!(json["stages"][0]["millis_max"], t.stages[0].millis_max);
        // Still a contract grasp.
        let back: crate::planner::Grasp = serde_json::from_value(json).expect("grasp JSON");
        assert_eq!(back.status, out.grasp.status);
    }
}
