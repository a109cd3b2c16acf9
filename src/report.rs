//! What every pipeline stage says about itself: its name, wall time, how many
//! points (or candidates) it left and one line of figures. Filtering (step 1)
//! and the planner (steps 2–7) both report through [`StageReport`]; the grasp
//! JSON carries the list as its extra `stages` field.

use std::time::Instant;

use serde::{Deserialize, Serialize};

/// Extra field `stages` of the grasp JSON: what one pipeline stage did and how long it took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageReport {
    /// Stage name (`distance_filter`, `voxel_grid`, `ransac_plane`, ...).
    pub name: String,
    /// Wall time, milliseconds.
    pub millis: f64,
    /// Points (or candidates) left after the stage.
    pub count: usize,
    /// One line of figures for people (`plane n=(0,0,1) d=0.000 inliers=81%`).
    #[serde(default)]
    pub detail: String,
}

impl StageReport {
    /// The report of a stage that started at `start` and ends now.
    pub fn since(name: &str, start: Instant, count: usize, detail: String) -> StageReport {
        StageReport {
            name: name.to_owned(),
            millis: millis_since(start),
            count,
            detail,
        }
    }
}

/// Milliseconds elapsed since `start`.
pub fn millis_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}
