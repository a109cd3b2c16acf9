//! The rows a reproduction writes: [`Row`] (`rows.csv`, one per object × view × seed),
//! [`CurvePoint`] (`curve.csv`, the series of Fig. 6 and Fig. 27) and [`TimingRow`]
//! (`timing.csv`, the only wall times), with their CSV text both ways.
//!
//! Floats are written in Rust's shortest round-trip form, so reading a CSV back gives the
//! same numbers and the same bytes when written again: `pcagrasp merge` rebuilds every
//! file from the shards' rows.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::planner::{Grasp, GraspStatus, ViewReport};
use crate::sim::TrialOutcome;

use super::config::Strategy;
use super::error::PaperError;

/// One (object, view) of a reproduction: the grasp's figures and what physics made of it.
/// Units in the column names; XOZ ΔZ and widths in millimetres as the paper prints them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Index of the object in the config (column order).
    pub object_index: usize,
    /// The object's label (the paper's column heading).
    pub object: String,
    /// Index of the view: fixed views first, then the seeded ones.
    pub view_index: usize,
    /// The fixed view's name (`paper`, `front`, `back`), or `seeded`.
    pub view: String,
    /// The seed of the view's noise (and of its camera, for a seeded view).
    pub seed: u64,
    /// The planner route asked for.
    pub strategy: Strategy,
    /// The (hand) camera, world frame, metres.
    pub camera_x_m: f64,
    /// See `camera_x_m`.
    pub camera_y_m: f64,
    /// See `camera_x_m`.
    pub camera_z_m: f64,
    /// Points the sensor returned (all cameras).
    pub scanned_points: usize,
    /// Points the planner used after step 1 filtering.
    pub points: usize,
    /// `ok` or `no_grasp`.
    pub status: GraspStatus,
    /// The no-grasp reason (snake_case), empty when ok.
    pub failure: String,
    /// XOY force balance of the grasp, eq. (5), radians.
    pub xoy_rad: Option<f64>,
    /// XOZ ΔZ of the grasp, eq. (10), millimetres.
    pub xoz_mm: Option<f64>,
    /// Grasp width, millimetres.
    pub width_mm: Option<f64>,
    /// Grasp centre height above the table, millimetres.
    pub height_mm: Option<f64>,
    /// Candidates of steps 6–7 (single view), or views searched (virtual viewpoints).
    pub num_candidates: usize,
    /// Physics verdict (`success`, `dropped`, ..., `refused`), or `not_run`.
    pub physics_status: String,
    /// Physics success (`false` when not run).
    pub physics_success: bool,
    /// Slip in the hand, millimetres.
    pub slip_mm: Option<f64>,
    /// Rotation in the hand, radians.
    pub slip_angle_rad: Option<f64>,
}

impl Row {
    /// Whether physics ran on this row.
    pub fn physics_ran(&self) -> bool {
        self.physics_status != "not_run"
    }

    /// Whether physics gave a verdict: it ran and the trial was a measurement (a trial
    /// marked `invalid`, e.g. for interpenetration, is neither a success nor a failure).
    pub fn has_verdict(&self) -> bool {
        self.physics_ran() && self.physics_status != "invalid"
    }

    /// The figures of a grasp into a row's grasp columns (everything but the indices,
    /// camera, counts and physics).
    pub fn set_grasp(&mut self, grasp: &Grasp) {
        self.status = grasp.status;
        self.failure = grasp.failure.map(|f| snake(&f)).unwrap_or_default();
        self.points = grasp.points;
        self.xoy_rad = grasp.xoy_angle.filter(|v| v.is_finite());
        self.xoz_mm = grasp.xoz_dz.filter(|v| v.is_finite()).map(|v| v * 1e3);
        self.width_mm = grasp.width.filter(|v| v.is_finite()).map(|v| v * 1e3);
        self.height_mm = grasp.position.map(|p| p[2] * 1e3);
    }

    /// The physics columns from a trial outcome.
    pub fn set_physics(&mut self, outcome: &TrialOutcome) {
        self.physics_status = snake(&outcome.status);
        self.physics_success = outcome.success;
        self.slip_mm = outcome.slip_m.map(|v| v * 1e3);
        self.slip_angle_rad = outcome.slip_angle_rad;
    }
}

/// A serde unit enum as its snake_case string (`too_wide`).
fn snake<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => String::new(),
    }
}

/// One point of a figure's series (`curve.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Index of the object in the config.
    pub object_index: usize,
    /// The object's label.
    pub object: String,
    /// View index (as in [`Row`]).
    pub view_index: usize,
    /// View name (as in [`Row`]).
    pub view: String,
    /// Fig. 6: the candidate's search index (0 = the lowest window, `select::Candidate`);
    /// Fig. 27: i of the virtual viewpoint θ_i (0 = the hand camera θ_0).
    pub index: usize,
    /// Fig. 27: θ_i about the principal axis, radians.
    pub theta_rad: Option<f64>,
    /// XOY force balance, eq. (5), radians.
    pub xoy_rad: Option<f64>,
    /// ΔZ, eq. (10), millimetres.
    pub xoz_mm: Option<f64>,
}

impl CurvePoint {
    /// The Fig. 27 series of one grasp: one point per `views` entry, in order.
    pub fn from_views(head: &Row, views: &[ViewReport]) -> Vec<CurvePoint> {
        views
            .iter()
            .enumerate()
            .map(|(i, v)| CurvePoint {
                object_index: head.object_index,
                object: head.object.clone(),
                view_index: head.view_index,
                view: head.view.clone(),
                index: i,
                theta_rad: v.theta_rad,
                xoy_rad: v.xoy_angle.filter(|x| x.is_finite()),
                xoz_mm: v.xoz_dz.filter(|x| x.is_finite()).map(|x| x * 1e3),
            })
            .collect()
    }
}

/// Wall times of one row (`timing.csv`), milliseconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingRow {
    /// Index of the object in the config.
    pub object_index: usize,
    /// The object's label.
    pub object: String,
    /// View index.
    pub view_index: usize,
    /// View name.
    pub view: String,
    /// Points the planner used after filtering.
    pub points: usize,
    /// Rendering (all cameras), milliseconds.
    pub scan_ms: f64,
    /// Planning (filtering included): the median of `plan_repeats` plans of the same
    /// cloud, milliseconds.
    pub plan_ms: f64,
    /// Plans timed.
    pub plan_repeats: usize,
    /// The physics trial, milliseconds (0 when not run).
    pub trial_ms: f64,
}

/// Rows as CSV text (header first).
///
/// # Errors
/// [`PaperError::Csv`] naming `name`.
pub fn to_csv<T: Serialize>(name: &str, rows: &[T], header: &[&str]) -> Result<String, PaperError> {
    let err = |e: csv::Error| PaperError::Csv {
        file: name.into(),
        message: e.to_string(),
    };
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(header).map_err(err)?;
    for r in rows {
        w.serialize(r).map_err(err)?;
    }
    let bytes = w.into_inner().map_err(|e| PaperError::Csv {
        file: name.into(),
        message: e.to_string(),
    })?;
    String::from_utf8(bytes).map_err(|e| PaperError::Csv {
        file: name.into(),
        message: e.to_string(),
    })
}

/// Reads rows from CSV text; the header must be exactly `header`.
///
/// # Errors
/// [`PaperError::Csv`] naming `file` and the line.
pub fn from_csv<T: for<'de> Deserialize<'de>>(
    file: &Path,
    text: &str,
    header: &[&str],
) -> Result<Vec<T>, PaperError> {
    let err = |message: String| PaperError::Csv {
        file: file.to_path_buf(),
        message,
    };
    let mut r = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let got = r.headers().map_err(|e| err(e.to_string()))?.clone();
    if got.iter().ne(header.iter().copied()) {
        return Err(err(format!(
            "header {:?}, expected {:?}",
            got.iter().collect::<Vec<_>>(),
            header
        )));
    }
    r.deserialize()
        .enumerate()
        .map(|(i, rec)| rec.map_err(|e| err(format!("line {}: {e}", i + 2))))
        .collect()
}

/// `rows.csv` columns, in order (the field names of [`Row`]).
pub const ROW_COLUMNS: [&str; 22] = [
    "object_index",
    "object",
    "view_index",
    "view",
    "seed",
    "strategy",
    "camera_x_m",
    "camera_y_m",
    "camera_z_m",
    "scanned_points",
    "points",
    "status",
    "failure",
    "xoy_rad",
    "xoz_mm",
    "width_mm",
    "height_mm",
    "num_candidates",
    "physics_status",
    "physics_success",
    "slip_mm",
    "slip_angle_rad",
];

/// `curve.csv` header.
pub const CURVE_COLUMNS: [&str; 8] = [
    "object_index",
    "object",
    "view_index",
    "view",
    "index",
    "theta_rad",
    "xoy_rad",
    "xoz_mm",
];

/// `timing.csv` header.
pub const TIMING_COLUMNS: [&str; 9] = [
    "object_index",
    "object",
    "view_index",
    "view",
    "points",
    "scan_ms",
    "plan_ms",
    "plan_repeats",
    "trial_ms",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_csv_round_trips_exactly_with_empty_fields() {
        let points = vec![
            CurvePoint {
                object_index: 0,
                object: "Spray bottle".into(),
                view_index: 3,
                view: "seeded".into(),
                index: 7,
                theta_rad: None,
                xoy_rad: Some(0.1 + 0.2),
                xoz_mm: Some(1e-7),
            },
            CurvePoint {
                object_index: 1,
                object: "Cup".into(),
                view_index: 0,
                view: "paper".into(),
                index: 0,
                theta_rad: Some(std::f64::consts::PI),
                xoy_rad: None,
                xoz_mm: None,
            },
        ];
        let text = to_csv("curve.csv", &points, &CURVE_COLUMNS).expect("csv");
        assert!(text.starts_with("object_index,object,view_index,view,index,"));
        let back: Vec<CurvePoint> =
            from_csv(Path::new("curve.csv"), &text, &CURVE_COLUMNS).expect("reads back");
        assert_eq!(back, points);
        assert_eq!(
            to_csv("curve.csv", &back, &CURVE_COLUMNS).expect("csv"),
            text
        );
        // A wrong header is refused, naming the file.
        let err =
            from_csv::<CurvePoint>(Path::new("x.csv"), &text, &TIMING_COLUMNS).expect_err("header");
        assert!(err.to_string().contains("x.csv"), "{err}");
    }
}
