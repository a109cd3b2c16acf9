//! Stage boundary sim → experiment (README "What physics says about the paper's
//! force-balance figures"): a tiny experiment runs and writes the CSV it should,
//! byte-identically on 1 and 2 threads; a misspelt key is an error naming the file and the
//! field, from the library and from `pcagrasp experiment`.

use std::collections::BTreeMap;
mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{repo_path as repo, run_pcagrasp};

use pcagrasp::experiment::TRIALS_COLUMNS;
use pcagrasp::experiment::{Experiment, ExperimentError, run_experiment_on, write_results};

/// 2 objects × 2 viewpoints × 2 selections, short hold and shake (physics of a few
/// simulated seconds).
fn tiny_config(dir: &Path) -> PathBuf {
    let text = format!(
        "name = \"tiny\"\n\
         objects = [{:?}, {:?}]\n\
         viewpoints_per_object = 2\n\
         seed = 11\n\
         noise = true\n\
         selections = [\"paper\", \"robust\"]\n\
         [trial]\n\
         hold_time_s = 0.2\n\
         shake_time_s = 0.25\n",
        repo("objects/water_bottle.toml"),
        repo("objects/oatmeal_box.toml"),
    );
    let file = dir.join("tiny.toml");
    std::fs::write(&file, text).expect("temp dir is writable");
    file
}

/// Runs the tiny experiment on `threads` workers; returns each result file's text.
fn run_tiny(threads: usize) -> BTreeMap<String, String> {
    let dir = tempfile::tempdir().expect("temp dir");
    let exp = Experiment::load(&tiny_config(dir.path())).expect("tiny config is valid");
    let res = run_experiment_on(&exp, Some(threads)).expect("tiny experiment runs");
    let out = dir.path().join("out");
    let files = write_results(&out, &exp, &res).expect("results written");
    files
        .iter()
        .map(|p| {
            let name = p.file_name().expect("file").to_string_lossy().into_owned();
            (
                name,
                std::fs::read_to_string(p).expect("written file reads"),
            )
        })
        .collect()
}

fn two_thread_run() -> &'static BTreeMap<String, String> {
    static RUN: OnceLock<BTreeMap<String, String>> = OnceLock::new();
    RUN.get_or_init(|| run_tiny(2))
}

#[test]
fn tiny_experiment_writes_header_and_rows() {
    let files = two_thread_run();
    let names: Vec<&str> = files.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "bins.csv",
            "correlations.csv",
            "metadata.json",
            "summary.csv",
            "summary.md",
            "timing.csv",
            "trials.csv"
        ]
    );
    let bins = &files["bins.csv"];
    assert!(bins.starts_with("rig,selection,figure,bin_low,bin_high,executed,successes,"));
    assert_eq!(bins.lines().count(), 1 + 2 * 15, "{bins}");
    let trials = &files["trials.csv"];
    let mut reader = csv::Reader::from_reader(trials.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    assert_eq!(header, TRIALS_COLUMNS);
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.expect("row")).collect();
    assert_eq!(rows.len(), 8, "{trials}");
    let col = |name: &str| {
        TRIALS_COLUMNS
            .iter()
            .position(|c| *c == name)
            .expect("column exists")
    };
    let keys: Vec<(String, String, String)> = rows
        .iter()
        .map(|r| {
            (
                r[col("object")].to_string(),
                r[col("viewpoint")].to_string(),
                r[col("selection")].to_string(),
            )
        })
        .collect();
    let expected: Vec<(String, String, String)> = ["water_bottle", "oatmeal_box"]
        .iter()
        .flat_map(|o| {
            ["0", "1"].iter().flat_map(move |v| {
                ["paper", "robust"]
                    .iter()
                    .map(move |s| (o.to_string(), v.to_string(), s.to_string()))
            })
        })
        .collect();
    assert_eq!(keys, expected);
    // The two selections of a viewpoint planned on the same scan: same seed, camera and
    // cloud size.
    for pair in rows.chunks(2) {
        assert_eq!(&pair[0][col("rig")], "single");
        for name in [
            "seed",
            "camera_x_m",
            "camera_y_m",
            "camera_z_m",
            "scanned_points",
        ] {
            assert_eq!(pair[0][col(name)], pair[1][col(name)], "{name}");
        }
    }
    for r in &rows {
        let status = &r[col("status")];
        assert!(
            [
                "success",
                "dropped",
                "slipped",
                "unreachable",
                "refused",
                "invalid"
            ]
            .contains(&status),
            "{status}"
        );
        let planned = &r[col("plan_status")];
        assert!(planned == "ok" || planned == "no_grasp", "{planned}");
        // A no_grasp is refused and carries the planner's reason; an ok grasp has a width.
        if planned == "no_grasp" {
            assert_eq!(status, "refused");
            assert!(!r[col("failure")].is_empty());
            assert!(r[col("width_m")].is_empty());
        } else {
            let w: f64 = r[col("width_m")].parse().expect("width is a number");
            assert!(w > 0.0 && w < 0.085, "{w}");
        }
        assert_eq!(
            &r[col("success")],
            if status == "success" { "true" } else { "false" }
        );
        // The camera lies 0.5–0.8 m from the object, above the table.
        let z: f64 = r[col("camera_z_m")].parse().expect("camera z");
        assert!(z > 0.1, "{z}");
        assert!(r[col("seed")].parse::<u64>().is_ok());
    }
    // No wall time in the deterministic files.
    assert!(!trials.contains("_ms"));
    assert!(!files["metadata.json"].contains("wall"));

    // summary.csv: per selection, one row per object, then `all`, whose counts add up.
    let mut s = csv::Reader::from_reader(files["summary.csv"].as_bytes());
    let head: Vec<String> = s
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let at = |name: &str| head.iter().position(|c| c == name).expect("column");
    let rows: Vec<csv::StringRecord> = s.records().map(|r| r.expect("row")).collect();
    let groups: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (&r[at("selection")], &r[at("object")]))
        .collect();
    assert_eq!(
        groups,
        [
            ("paper", "water_bottle"),
            ("paper", "oatmeal_box"),
            ("paper", "all"),
            ("robust", "water_bottle"),
            ("robust", "oatmeal_box"),
            ("robust", "all"),
        ]
    );
    for arm in rows.chunks(3) {
        assert_eq!(&arm[2][at("trials")], "4");
        let successes: usize = arm[..2]
            .iter()
            .map(|r| r[at("successes")].parse::<usize>().expect("n"))
            .sum();
        assert_eq!(
            arm[2][at("successes")].parse::<usize>().expect("n"),
            successes
        );
        let (lo, hi): (f64, f64) = (
            arm[2][at("wilson_low")].parse().expect("low"),
            arm[2][at("wilson_high")].parse().expect("high"),
        );
        assert!((0.0..=1.0).contains(&lo) && lo <= hi && hi <= 1.0);
    }

    // correlations.csv: the two claims plus the success rows.
    let c = &files["correlations.csv"];
    assert!(
        c.starts_with("rig,selection,friction,x,y,population,n,spearman_rho,p_value\n"),
        "{c}"
    );
    for selection in ["paper", "robust"] {
        for pair in ["xoz_dz_m,rotation_rad", "xoy_angle_rad,slip_m"] {
            let row = format!("single,{selection},object,{pair},executed,");
            assert!(c.contains(&row), "{row} in {c}");
        }
    }
    let meta: serde_json::Value =
        serde_json::from_str(&files["metadata.json"]).expect("metadata is JSON");
    assert_eq!(meta["seed"], 11);
    assert!(meta["crate_versions"]["rapier3d"].as_str().is_some());
    let md = &files["summary.md"];
    assert!(md.contains("| success rate, all trials |"));
    assert!(md.contains("## Rig single, selection paper"), "{md}");
    assert!(md.contains("## Rig single, selection robust"), "{md}");
}

#[test]
fn same_bytes_with_one_and_two_threads() {
    let one = run_tiny(1);
    let two = two_thread_run();
    for name in [
        "trials.csv",
        "summary.csv",
        "correlations.csv",
        "summary.md",
        "metadata.json",
    ] {
        assert!(
            one[name] == two[name],
            "{name} differs:\n{}\n---\n{}",
            one[name],
            two[name]
        );
    }
}

#[test]
fn misspelt_key_names_file_and_field() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("typo.toml");
    std::fs::write(
        &file,
        "objects = \"all\"\nseed = 1\n[viewpoints]\nmin_distanse_m = 0.4\n",
    )
    .expect("write");
    let err = Experiment::load(&file).expect_err("misspelt key");
    assert!(matches!(err, ExperimentError::Parse { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains(&file.display().to_string()), "{text}");
    assert!(text.contains("min_distanse_m"), "{text}");
    // The CLI reports it and exits 2.
    let out = run_pcagrasp([Path::new("experiment"), file.as_path()]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("min_distanse_m") && stderr.contains("typo.toml"),
        "{stderr}"
    );
}

#[test]
fn one_selection_from_the_command_line_gives_the_same_rows() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = tiny_config(dir.path());
    let out_dir = dir.path().join("paper_only");
    let out = run_pcagrasp([
        Path::new("experiment"),
        config.as_path(),
        Path::new("--selections"),
        Path::new("paper"),
        Path::new("--out"),
        out_dir.as_path(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let one = std::fs::read_to_string(out_dir.join("trials.csv")).expect("trials.csv");
    let both = &two_thread_run()["trials.csv"];
    // The header, then the paper rows of the two-selection run, in order.
    let paper_rows: Vec<&str> = both
        .lines()
        .enumerate()
        .filter(|(i, l)| *i == 0 || l.split(',').nth(3) == Some("paper"))
        .map(|(_, l)| l)
        .collect();
    assert!(paper_rows.len() > 1, "the tiny run has paper rows");
    assert_eq!(one.lines().collect::<Vec<_>>(), paper_rows);

    let out = run_pcagrasp([
        Path::new("experiment"),
        config.as_path(),
        Path::new("--rigs"),
        Path::new("single,single"),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--rigs"), "{stderr}");
}
