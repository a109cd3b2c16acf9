//! How the paper's figures relate to physics: Spearman correlations of XOY angle and ΔZ
//! with the trial outcomes (`correlations.csv`) and success by bins of ΔZ, XOY angle and
//! grasp height (`bins.csv`).

use super::*;

/// One correlation of `correlations.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Correlation {
    /// The arm's rig.
    pub rig: String,
    /// The arm's grasp selection.
    pub selection: String,
    /// `object` or the swept coefficient.
    pub friction: String,
    /// The planner's figure (column of `trials.csv`).
    pub x: &'static str,
    /// The physics measure.
    pub y: &'static str,
    /// ρ, n and p.
    pub spearman: Spearman,
}

/// The planner figure → physics measure pairs, over executed trials: the paper's XOZ claim
/// (|ΔZ| rotates the object, eq. 10, "rotation of the object around the Y axis"), its XOY
/// claim (a larger angle is less stable, step 6), and both figures against success.
pub fn correlations(res: &ExperimentResults) -> Vec<Correlation> {
    type Getter = fn(&TrialRecord) -> Option<f64>;
    let pairs: [(&str, Getter, &str, Getter); 5] = [
        (
            "xoz_dz_m",
            |r| r.grasp.xoz_dz.map(f64::abs),
            "rotation_rad",
            |r| r.outcome.slip_angle_rad,
        ),
        (
            "xoz_dz_m",
            |r| r.grasp.xoz_dz.map(f64::abs),
            "abs_rotation_about_pad_axis_rad",
            |r| r.outcome.slip_rotation_in_gripper_rad.map(|v| v[0].abs()),
        ),
        (
            "xoy_angle_rad",
            |r| r.grasp.xoy_angle,
            "slip_m",
            |r| r.outcome.slip_m,
        ),
        (
            "xoz_dz_m",
            |r| r.grasp.xoz_dz.map(f64::abs),
            "success",
            |r| Some(if r.outcome.success { 1.0 } else { 0.0 }),
        ),
        (
            "xoy_angle_rad",
            |r| r.grasp.xoy_angle,
            "success",
            |r| Some(if r.outcome.success { 1.0 } else { 0.0 }),
        ),
    ];
    let groups: BTreeMap<(usize, usize), (String, String, String)> = res
        .records
        .iter()
        .map(|r| {
            let (arm, rig, selection) = arm_of(r);
            ((arm, r.friction_index), (rig, selection, friction_label(r)))
        })
        .collect();
    let mut out = Vec::new();
    for ((arm, fi), (rig, selection, label)) in groups {
        for (xn, xf, yn, yf) in pairs {
            let (xs, ys): (Vec<f64>, Vec<f64>) = res
                .records
                .iter()
                .filter(|r| r.arm_index == arm && r.friction_index == fi && executed(r))
                .filter_map(|r| Some((xf(r)?, yf(r)?)))
                .unzip();
            out.push(Correlation {
                rig: rig.clone(),
                selection: selection.clone(),
                friction: label.clone(),
                x: xn,
                y: yn,
                spearman: spearman(&xs, &ys),
            });
        }
    }
    out
}

/// The bins of `bins.csv`: (figure, column unit, bin edges). The last bin is open.
const BINS: [(&str, &[f64]); 3] = [
    ("xoz_dz_m", &[0.0, 0.002, 0.005, 0.01, 0.02]),
    ("xoy_angle_rad", &[0.0, 0.01, 0.05, 0.15, 0.4]),
    ("grasp_height_m", &[0.0, 0.03, 0.06, 0.1, 0.15]),
];

/// `bins.csv` as text: per arm, of the executed grasps ([`executed`]), how many succeeded, per bin of
/// |ΔZ| (eq. 10), of the XOY angle (eq. 5) and of the grasp centre's height above the
/// table, with the 95 % Wilson interval. A monotone fall with the figure is what the
/// paper's claim predicts; a correlation can hide it when most grasps sit in one bin.
pub fn bins_csv(res: &ExperimentResults) -> Result<String, ExperimentError> {
    let mut w = CsvText::new([
        "rig",
        "selection",
        "figure",
        "bin_low",
        "bin_high",
        "executed",
        "successes",
        "success_rate",
        "wilson_low",
        "wilson_high",
    ])?;
    let arms: BTreeMap<usize, (String, String)> = res
        .records
        .iter()
        .map(|r| {
            let (arm, rig, selection) = arm_of(r);
            (arm, (rig, selection))
        })
        .collect();
    for ((arm, (rig, selection)), (figure, edges)) in
        arms.iter().flat_map(|a| BINS.iter().map(move |b| (a, b)))
    {
        let (figure, edges): (&str, &[f64]) = (figure, edges);
        let value = |r: &TrialRecord| -> Option<f64> {
            match figure {
                "xoz_dz_m" => r.grasp.xoz_dz.map(f64::abs),
                "xoy_angle_rad" => r.grasp.xoy_angle,
                _ => r.grasp.position.map(|p| p[2]),
            }
        };
        for (i, &low) in edges.iter().enumerate() {
            let high = edges.get(i + 1).copied().unwrap_or(f64::INFINITY);
            let (mut n, mut k) = (0usize, 0usize);
            for r in res
                .records
                .iter()
                .filter(|r| r.arm_index == *arm && executed(r))
            {
                if value(r).is_some_and(|v| v >= low && v < high) {
                    n += 1;
                    k += usize::from(r.outcome.success);
                }
            }
            let rate = (n > 0).then(|| k as f64 / n as f64);
            let wilson = wilson_interval(k, n, Z_95);
            w.row([
                rig.clone(),
                selection.clone(),
                figure.to_string(),
                f6(low),
                if high.is_finite() {
                    f6(high)
                } else {
                    "inf".into()
                },
                n.to_string(),
                k.to_string(),
                opt6(rate),
                opt6(wilson.map(|(lo, _)| lo)),
                opt6(wilson.map(|(_, hi)| hi)),
            ])?;
        }
    }
    w.finish()
}

/// `correlations.csv` as text.
pub fn correlations_csv(cs: &[Correlation]) -> Result<String, ExperimentError> {
    let mut w = CsvText::new([
        "rig",
        "selection",
        "friction",
        "x",
        "y",
        "population",
        "n",
        "spearman_rho",
        "p_value",
    ])?;
    for c in cs {
        w.row([
            c.rig.clone(),
            c.selection.clone(),
            c.friction.clone(),
            c.x.to_string(),
            c.y.to_string(),
            "executed".to_string(),
            c.spearman.n.to_string(),
            opt6(c.spearman.rho),
            opt6(c.spearman.p_value),
        ])?;
    }
    w.finish()
}
