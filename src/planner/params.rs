//! [`PlannerParams`]: the planner's tuning, its defaults, ranges and the
//! `--param KEY=VALUE` setter.

use super::error::PlanError;
use super::select::{RobustParams, Selection};
use super::viewpoint_change::ViewpointParams;
use std::borrow::Cow;

use crate::cloud::filter::{FilterOrder, FilterParams};

/// Tuning of the single-view planner (paper Sec. II, steps 3–7).
///
/// The gripper fields are the ones the physics gripper also reads (one
/// source of truth: `sim::gripper`). Defaults suit a 640 × 480 depth camera
/// 0.5–1 m from a hand-sized object after a 3–5 mm voxel grid.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    /// Widest finger opening G_r (step 5), metres (default 0.085, the
    /// simulated parallel gripper's stroke).
    pub gripper_range_m: f64,
    /// Finger-pad height along the principal axis: a candidate window spans
    /// this many metres of consecutive scanlines (step 6), metres (default 0.02).
    pub finger_pad_height_m: f64,
    /// Scanline spacing Δy of eq. (4) (step 5), metres (default 0.005: about
    /// one point spacing after the voxel grid, so every scanline has its own
    /// contour crossings and a 2 cm pad window holds 5 scanlines).
    pub scan_step_m: f64,
    /// Alpha of the concave hull (step 4): the largest circumradius of a
    /// Delaunay triangle of the XOY projection that still counts as inside,
    /// metres (default 0.01: 2–3× a 3–5 mm point spacing, so the sampling gaps
    /// of one view are bridged, while notches wider than ~2 cm, such as the
    /// gap under a mug's handle, stay open).
    pub hull_alpha_m: f64,
    /// Grid cell for thinning the XOY projection before the triangulation
    /// (step 4), metres; 0 disables (default 0.005, the step 1 voxel size and
    /// the scanline step Δy; the triangulation is the
    /// planner's costliest step, ~1 µs per point). Only clouds denser than
    /// the grid are thinned (a voxel-filtered cloud hardly is); each
    /// row of cells keeps its leftmost and rightmost point, so the widths stay
    /// exact and the contour moves by under one cell elsewhere.
    /// Deviation from paper: the paper triangulates every point; thinning
    /// keeps step 4 within the speed target for 20 000-point objects.
    pub hull_grid_m: f64,
    /// Step 6 limit (paper risk 3, the angle δ): the largest angle between
    /// the two fitted side lines, radians (default 2·atan(0.2) ≈ 0.395). Each
    /// finger pushes along the closing direction; a side tilted by θ from Y
    /// squeezes the object out when θ exceeds the friction-cone half-angle
    /// atan μ. With the tilt shared by both sides, δ ≤ 2·atan μ; μ = 0.2 is a
    /// conservative plastic-on-rubber figure. It accepts every grasp of the
    /// paper's Tables I–II except the cup (0.797).
    pub max_xoy_angle_rad: f64,
    /// Step 7 threshold Z_dif_max (paper risk 4): a candidate is kept when
    /// ΔZ < this, metres (default 0.02). The paper leaves the value to the
    /// system; its accepted grasps show ΔZ up to 2.6 mm (Tables I–II), but
    /// those are the best candidates, not the limit. We take the finger-pad
    /// depth along `approach` (20 mm on our gripper): the palm goes to the
    /// mean depth of the two contact regions, so with ΔZ below one pad depth
    /// both contacts land on the pads; beyond it one finger closes on air or
    /// on an edge. A 5 mm limit rejected every grasp on a box seen corner-on
    /// (the real `milk.pcd` carton: ΔZ ≥ 14.8 mm), where a parallel gripper
    /// turns the box into a face grasp; whether ΔZ predicts the rotation is
    /// what the physics experiment measures (README).
    pub max_xoz_dz_m: f64,
    /// Half-width of the contact regions (step 7, eq. 9): points within this
    /// x distance of a scanline's left (right) crossing are left (right)
    /// contact points, metres (default 0.005, one point spacing: the strip a
    /// finger pad touches).
    pub contact_band_m: f64,
    /// Fewest points for a principal axis (risk 1), count (default 10).
    pub min_points: usize,
    /// Risk 1: λ1 must be at least this times λ2 for the principal axis to be
    /// trusted, unitless (default 1.2: the axis of a square face or a sphere,
    /// λ1 ≈ λ2, swings with every noisy point; a bottle seen side-on has ≈ 7).
    pub min_eigen_ratio: f64,
    /// Round objects (a mug with its handle, a can or cup seen from above):
    /// when PCA is ambiguous (λ1 < `min_eigen_ratio` · λ2) and up is known (a
    /// support plane was removed, the cloud's pose is known, or `--up` was
    /// given), use up as the principal axis instead of failing with
    /// `no_principal_axis` (default true).
    /// Deviation from paper: the paper stops at risk 1; an object standing on
    /// a table has its support normal as a natural axis, and both real mug
    /// scans then get a grasp across the body (README "On the real scans").
    /// `false`, or `selection = "paper"`, is the paper's step 3.
    pub axis_fallback: bool,
    /// When the eq. (3) view gives no grasp in steps 4–7, turn the viewpoint
    /// (and so the closing direction) about the principal axis by up to this
    /// angle either way, radians (default 60° = π/3); 0 is the paper's single
    /// view. Deviation from paper: the virtual viewpoints of Sec. V (eq. 8)
    /// applied to one view, kept within the part of the object this camera
    /// saw; where eq. (3)'s closing direction crosses a mug's handle, a turn
    /// closes across the body instead. The first turn that passes wins.
    /// `selection = "paper"` never turns ([`Self::view_turn_max_rad()`]).
    pub view_turn_max_rad: f64,
    /// Step Δθ between the turned viewpoints, radians (default 15° = π/12).
    pub view_turn_step_rad: f64,
    /// How the best of the candidates passing steps 6–7 is chosen (default
    /// `robust`; `paper` is the paper's rule, used for its tables). Deviation from
    /// paper: see [`Selection::Robust`]. On the command line `--param selection=paper`.
    pub selection: Selection,
    /// Tuning of `selection = "robust"` (the TOML table `[robust]`; on the command
    /// line `--param robust.min_height_m=0.04`).
    pub robust: RobustParams,
    /// Step 1 filtering ([`plan`](super::plan) only;
    /// [`plan_object`](super::plan_object) takes isolated points): range gate, voxel grid, table removal, object cluster. In a
    /// TOML file these are `filter.order` and the tables `[filter.distance]`, `[filter.voxel]`,
    /// `[filter.plane]`, `[filter.cluster]`; on the command line
    /// `--param filter.voxel.voxel_size_m=0.004` or `--param filter.order=paper`. The
    /// planner runs [`Self::filter_params`] (the paper's order under `selection = "paper"`).
    pub filter: FilterParams,
    /// The viewpoint change after a failed view (paper Sec. II.C, [`next_viewpoint`](super::next_viewpoint)):
    /// the `next_view` of [`plan`](super::plan) and the closed loop's moves (the TOML table
    /// `[viewpoint]`; on the command line `--param viewpoint.min_rotation_deg=10`).
    pub viewpoint: ViewpointParams,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            gripper_range_m: 0.085,
            finger_pad_height_m: 0.02,
            scan_step_m: 0.005,
            hull_alpha_m: 0.01,
            hull_grid_m: 0.005,
            max_xoy_angle_rad: 2.0 * 0.2f64.atan(),
            max_xoz_dz_m: 0.02,
            contact_band_m: 0.005,
            min_points: 10,
            min_eigen_ratio: 1.2,
            axis_fallback: true,
            view_turn_max_rad: std::f64::consts::FRAC_PI_3,
            view_turn_step_rad: std::f64::consts::PI / 12.0,
            selection: Selection::default(),
            robust: RobustParams::default(),
            filter: FilterParams::default(),
            viewpoint: ViewpointParams::default(),
        }
    }
}

impl PlannerParams {
    /// The keys [`PlannerParams::set`] accepts (the field names); it also takes
    /// `selection` (`paper` or `robust`) and the paths `robust.*`, `filter.*`,
    /// `viewpoint.*` ([`ViewpointParams::KEYS`]).
    pub const KEYS: [&'static str; 13] = [
        "gripper_range_m",
        "finger_pad_height_m",
        "scan_step_m",
        "hull_alpha_m",
        "hull_grid_m",
        "max_xoy_angle_rad",
        "max_xoz_dz_m",
        "contact_band_m",
        "min_points",
        "min_eigen_ratio",
        "axis_fallback",
        "view_turn_max_rad",
        "view_turn_step_rad",
    ];

    /// Whether step 3 may take up as the axis of a round view: [`Self::axis_fallback`]
    /// under the robust selection; never under `selection = "paper"`, which is the paper's
    /// step 3 exactly (risk 1).
    pub fn uses_axis_fallback(&self) -> bool {
        self.axis_fallback && self.selection == Selection::Robust
    }

    /// The largest turn of the closing direction about the axis after a failed eq. (3)
    /// view, radians: [`Self::view_turn_max_rad`] under the robust selection; 0 (the
    /// paper's single view) under `selection = "paper"`.
    pub fn view_turn_max_rad(&self) -> f64 {
        if self.selection == Selection::Robust {
            self.view_turn_max_rad
        } else {
            0.0
        }
    }

    /// The step 1 parameters as [`plan`](super::plan) and [`plan_dual`](super::plan_dual)
    /// run them: [`Self::filter`], whose `order` is
    /// [`FilterOrder::PlaneFirst`] by default (support planes removed before the voxel
    /// grid; Deviation from paper: see [`FilterOrder::PlaneFirst`]), under the robust
    /// selection; under `selection = "paper"` always [`FilterOrder::Paper`], the paper's
    /// step 1 exactly (voxel grid, then RANSAC on the voxels).
    pub fn filter_params(&self) -> Cow<'_, FilterParams> {
        if self.selection == Selection::Robust || self.filter.order == FilterOrder::Paper {
            Cow::Borrowed(&self.filter)
        } else {
            Cow::Owned(FilterParams {
                order: FilterOrder::Paper,
                ..self.filter.clone()
            })
        }
    }

    /// Set one field from text (the CLI's `--param KEY=VALUE`), then check it.
    /// An unknown key gives [`PlanError::UnknownParam`], a value that does not
    /// parse or is out of range [`PlanError::InvalidParams`] naming the key.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), PlanError> {
        fn num(field: &'static str, value: &str) -> Result<f64, PlanError> {
            value
                .trim()
                .parse::<f64>()
                .map_err(|e| PlanError::InvalidParams {
                    field,
                    message: format!("cannot parse {value:?} as a number: {e}"),
                })
        }
        let mut next = self.clone();
        match key {
            "gripper_range_m" => next.gripper_range_m = num("gripper_range_m", value)?,
            "finger_pad_height_m" => next.finger_pad_height_m = num("finger_pad_height_m", value)?,
            "scan_step_m" => next.scan_step_m = num("scan_step_m", value)?,
            "hull_alpha_m" => next.hull_alpha_m = num("hull_alpha_m", value)?,
            "hull_grid_m" => next.hull_grid_m = num("hull_grid_m", value)?,
            "max_xoy_angle_rad" => next.max_xoy_angle_rad = num("max_xoy_angle_rad", value)?,
            "max_xoz_dz_m" => next.max_xoz_dz_m = num("max_xoz_dz_m", value)?,
            "contact_band_m" => next.contact_band_m = num("contact_band_m", value)?,
            "min_eigen_ratio" => next.min_eigen_ratio = num("min_eigen_ratio", value)?,
            "view_turn_max_rad" => next.view_turn_max_rad = num("view_turn_max_rad", value)?,
            "view_turn_step_rad" => next.view_turn_step_rad = num("view_turn_step_rad", value)?,
            "axis_fallback" => {
                next.axis_fallback =
                    value
                        .trim()
                        .parse::<bool>()
                        .map_err(|e| PlanError::InvalidParams {
                            field: "axis_fallback",
                            message: format!("cannot parse {value:?} as true/false: {e}"),
                        })?
            }
            "min_points" => {
                next.min_points =
                    value
                        .trim()
                        .parse::<usize>()
                        .map_err(|e| PlanError::InvalidParams {
                            field: "min_points",
                            message: format!("cannot parse {value:?} as a count: {e}"),
                        })?
            }
            "selection" => {
                next.selection = value.parse().map_err(|message| PlanError::InvalidParam {
                    key: key.to_string(),
                    message,
                })?
            }
            // Not through `set_by_path`: the default is not written out (FilterParams).
            "filter.order" => {
                next.filter.order = value.parse().map_err(|message| PlanError::InvalidParam {
                    key: key.to_string(),
                    message,
                })?
            }
            _ => {
                if let Some(path) = key.strip_prefix("filter.") {
                    next.filter = set_by_path(&next.filter, key, path, value)?
                } else if let Some(path) = key.strip_prefix("robust.") {
                    next.robust = set_by_path(&next.robust, key, path, value)?
                } else if let Some(path) = key.strip_prefix("viewpoint.") {
                    // The error names the whole key (`viewpoint.min_rotation_deg`).
                    next.viewpoint.set(path, value).map_err(|e| match e {
                        PlanError::InvalidParams { message, .. } => PlanError::InvalidParam {
                            key: key.to_string(),
                            message,
                        },
                        other => other,
                    })?
                } else {
                    return Err(PlanError::UnknownParam {
                        key: key.to_string(),
                    });
                }
            }
        }
        next.validate()?;
        *self = next;
        Ok(())
    }

    /// Check every field's range; the error names the first bad field.
    pub fn validate(&self) -> Result<(), PlanError> {
        let check = |field: &'static str, v: f64, lo: f64, hi: f64, allow_zero: bool| {
            let ok = v.is_finite() && ((v > lo && v <= hi) || (allow_zero && v == 0.0));
            if ok {
                Ok(())
            } else {
                Err(PlanError::InvalidParams {
                    field,
                    message: format!("{v} is outside ({lo}, {hi}]"),
                })
            }
        };
        check("gripper_range_m", self.gripper_range_m, 0.0, 10.0, false)?;
        check(
            "finger_pad_height_m",
            self.finger_pad_height_m,
            0.0,
            10.0,
            false,
        )?;
        check("scan_step_m", self.scan_step_m, 1e-5, 10.0, false)?;
        check("hull_alpha_m", self.hull_alpha_m, 0.0, 10.0, false)?;
        check("hull_grid_m", self.hull_grid_m, 1e-5, 10.0, true)?;
        check(
            "max_xoy_angle_rad",
            self.max_xoy_angle_rad,
            0.0,
            std::f64::consts::PI,
            true,
        )?;
        check("max_xoz_dz_m", self.max_xoz_dz_m, 0.0, 10.0, false)?;
        check("contact_band_m", self.contact_band_m, 0.0, 10.0, false)?;
        check("min_eigen_ratio", self.min_eigen_ratio, 0.0, 1e12, false)?;
        check(
            "view_turn_max_rad",
            self.view_turn_max_rad,
            0.0,
            std::f64::consts::PI,
            true,
        )?;
        check(
            "view_turn_step_rad",
            self.view_turn_step_rad,
            1e-3,
            std::f64::consts::PI,
            false,
        )?;
        let r = &self.robust;
        for (field, v) in [
            ("robust.min_height_m", r.min_height_m),
            ("robust.min_below_top_m", r.min_below_top_m),
            ("robust.min_side_clearance_m", r.min_side_clearance_m),
            ("robust.min_width_m", r.min_width_m),
            ("robust.open_margin_m", r.open_margin_m),
            ("robust.pre_grasp_distance_m", r.pre_grasp_distance_m),
            ("robust.finger_thickness_m", r.finger_thickness_m),
            ("robust.finger_tip_m", r.finger_tip_m),
            ("robust.finger_base_m", r.finger_base_m),
            ("robust.palm_depth_m", r.palm_depth_m),
            ("robust.palm_half_width_m", r.palm_half_width_m),
            ("robust.palm_half_height_m", r.palm_half_height_m),
            ("robust.support_clearance_m", r.support_clearance_m),
            ("robust.depth_offset_m", r.depth_offset_m),
            ("robust.max_pull_back_m", r.max_pull_back_m),
        ] {
            check(field, v, 0.0, 10.0, true)?;
        }
        if self.finger_pad_height_m / self.scan_step_m > 1e5 {
            return Err(PlanError::InvalidParams {
                field: "scan_step_m",
                message: "more than 1e5 scanlines per finger pad".into(),
            });
        }
        if self.min_points > 1_000_000_000 {
            return Err(PlanError::InvalidParams {
                field: "min_points",
                message: format!("{} is absurdly large", self.min_points),
            });
        }
        self.viewpoint.validate()
    }
}

/// Set the field at dotted `path` of a serde struct from text, keeping the
/// field's type (number, integer, boolean or enum name), by a round trip
/// through a TOML value so that the struct's own validation
/// (`deny_unknown_fields`, enum names) applies. `key` is the full key, for
/// messages.
fn set_by_path<T>(current: &T, key: &str, path: &str, value: &str) -> Result<T, PlanError>
where
    T: serde::Serialize + serde::de::DeserializeOwned,
{
    let unknown = || PlanError::UnknownParam {
        key: key.to_string(),
    };
    let invalid = |message: String| PlanError::InvalidParam {
        key: key.to_string(),
        message,
    };
    let mut root = toml::Value::try_from(current).map_err(|e| invalid(e.to_string()))?;
    let mut slot = &mut root;
    for part in path.split('.') {
        slot = slot
            .as_table_mut()
            .and_then(|table| table.get_mut(part))
            .ok_or_else(unknown)?;
    }
    let text = value.trim();
    *slot = match slot {
        toml::Value::Float(_) => toml::Value::Float(
            text.parse()
                .map_err(|e| invalid(format!("cannot parse {text:?} as a number: {e}")))?,
        ),
        toml::Value::Integer(_) => toml::Value::Integer(
            text.parse()
                .map_err(|e| invalid(format!("cannot parse {text:?} as an integer: {e}")))?,
        ),
        toml::Value::Boolean(_) => toml::Value::Boolean(
            text.parse()
                .map_err(|e| invalid(format!("cannot parse {text:?} as true/false: {e}")))?,
        ),
        toml::Value::String(_) => toml::Value::String(text.to_string()),
        _ => return Err(unknown()),
    };
    root.try_into()
        .map_err(|e: toml::de::Error| invalid(e.message().to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_parses_checks_and_names_the_key() {
        let mut p = PlannerParams::default();
        p.set("scan_step_m", "0.004").expect("valid");
        assert_eq!(p.scan_step_m, 0.004);
        p.set("min_points", "25").expect("valid");
        assert_eq!(p.min_points, 25);
        assert_eq!(p.selection, Selection::Robust);
        p.set("selection", "paper").expect("valid");
        assert_eq!(p.selection, Selection::Paper);
        assert!(matches!(
            p.set("selection", "best"),
            Err(PlanError::InvalidParam { .. })
        ));
        assert_eq!(p.filter.order, FilterOrder::PlaneFirst);
        p.set("filter.order", "paper").expect("valid");
        assert_eq!(p.filter.order, FilterOrder::Paper);
        p.set("filter.order", "plane_first").expect("valid");
        assert_eq!(p.filter.order, FilterOrder::PlaneFirst);
        assert!(matches!(
            p.set("filter.order", "voxel_last"),
            Err(PlanError::InvalidParam { .. })
        ));
        p.set("robust.min_height_m", "0.04").expect("valid");
        assert_eq!(p.robust.min_height_m, 0.04);
        assert!(p.set("robust.min_height_m", "-1").is_err());
        assert_eq!(
            p.set("robust.bogus", "1"),
            Err(PlanError::UnknownParam {
                key: "robust.bogus".into()
            })
        );
        assert_eq!(
            p.set("scan_stp_m", "1"),
            Err(PlanError::UnknownParam {
                key: "scan_stp_m".into()
            })
        );
        let e = p.set("hull_alpha_m", "abc").unwrap_err();
        assert!(matches!(
            e,
            PlanError::InvalidParams {
                field: "hull_alpha_m",
                ..
            }
        ));
        let e = p.set("gripper_range_m", "-1").unwrap_err();
        assert!(matches!(
            e,
            PlanError::InvalidParams {
                field: "gripper_range_m",
                ..
            }
        ));
        assert_eq!(
            p.gripper_range_m, 0.085,
            "a failed set leaves the params alone"
        );
        for key in PlannerParams::KEYS {
            let mut q = PlannerParams::default();
            q.set(key, "0.01")
                .or_else(|_| q.set(key, "10"))
                .or_else(|_| q.set(key, "false"))
                .expect(key);
        }
    }

    #[test]
    fn params_deserialize_with_defaults_and_reject_unknown_fields() {
        let p: PlannerParams = serde_json::from_str(r#"{"scan_step_m": 0.003}"#).expect("ok");
        assert_eq!(p.scan_step_m, 0.003);
        assert_eq!(p.gripper_range_m, 0.085);
        assert!(serde_json::from_str::<PlannerParams>(r#"{"bogus": 1}"#).is_err());
    }
}
