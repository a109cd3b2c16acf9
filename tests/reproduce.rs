//! `pcagrasp reproduce` and its parts (README "Reproducing the paper"): config validation,
//! byte-identical outputs (1 and 2 threads, against committed files), shards + merge equal
//! one run, the Table I config at reduced seeds, and the Fig. 27 / Table III path on
//! hand-built `Grasp.views`.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{repo_path as repo, run_pcagrasp};
use pcagrasp::experiment::paper::{
    CurvePoint, GitState, PaperConfig, PaperError, PaperFiles, PaperRun, Row, Shard, TIMING_FILES,
    merge_shards, run_paper, write_shard,
};
use pcagrasp::planner::{GraspStatus, ViewReport};

fn small_config() -> PaperConfig {
    PaperConfig::load(&repo("tests/data/reproduce_small.toml")).expect("small config is valid")
}

fn git() -> GitState {
    GitState {
        revision: "test".into(),
        dirty: Some(false),
    }
}

fn run_on(cfg: &PaperConfig, threads: usize, shard: Option<Shard>) -> PaperRun {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
        .install(|| run_paper(cfg, shard, &|| {}))
        .expect("the config runs")
}

/// The deterministic files of a result folder's texts: timing files dropped, and the git
/// lines of metadata.json (they change with every commit).
fn deterministic(files: &[(String, String)]) -> BTreeMap<String, String> {
    files
        .iter()
        .filter(|(n, _)| !TIMING_FILES.contains(&n.as_str()))
        .map(|(n, t)| {
            let t = if n == "metadata.json" {
                t.lines()
                    .filter(|l| !l.contains("\"git_revision\"") && !l.contains("\"git_dirty\""))
                    .collect::<Vec<_>>()
                    .join("\n")
            } else {
                t.clone()
            };
            (n.clone(), t)
        })
        .collect()
}

fn read_dir_files(dir: &Path) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(dir)
        .expect("folder exists")
        .map(|e| {
            let p = e.expect("entry").path();
            (
                p.file_name().expect("file").to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).expect("text file"),
            )
        })
        .collect();
    out.sort();
    out
}

#[test]
fn small_config_is_byte_identical_on_1_and_2_threads_and_matches_committed_files() {
    let cfg = small_config();
    let one = PaperFiles::new(&cfg, &run_on(&cfg, 1, None), &git()).expect("files");
    let two = PaperFiles::new(&cfg, &run_on(&cfg, 2, None), &git()).expect("files");
    let (a, b) = (deterministic(&one.files), deterministic(&two.files));
    assert_eq!(a, b, "1 and 2 threads differ");
    for name in [
        "rows.csv",
        "curve.csv",
        "table.md",
        "reproduce_small.svg",
        "metadata.json",
    ] {
        assert!(a.contains_key(name), "{name} missing");
    }
    // 1 object × (1 fixed + 2 seeded) views.
    assert_eq!(a["rows.csv"].lines().count(), 1 + 3);
    let committed = repo("tests/data/reproduce_small");
    if std::env::var_os("PCAGRASP_BLESS").is_some() {
        one.write_into(&committed).expect("bless");
        for t in TIMING_FILES {
            let _ = std::fs::remove_file(committed.join(t));
        }
    }
    let expected = deterministic(&read_dir_files(&committed));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        expected.keys().collect::<Vec<_>>(),
        "file set differs from tests/data/reproduce_small (PCAGRASP_BLESS=1 regenerates)"
    );
    for (name, text) in &a {
        assert_eq!(
            text, &expected[name],
            "{name} differs from tests/data/reproduce_small/{name} (after a deliberate change \
             of the planner, sensor or physics: PCAGRASP_BLESS=1 cargo test --release --test \
             reproduce)"
        );
    }
}

#[test]
fn shards_merged_equal_one_run_and_bad_shard_sets_are_refused() {
    let cfg = small_config();
    let whole = PaperFiles::new(&cfg, &run_on(&cfg, 2, None), &git()).expect("files");
    let tmp = tempfile::tempdir().expect("tmp");
    let mut dirs = Vec::new();
    for i in [1, 0] {
        let shard = Shard { index: i, count: 2 };
        let dir = tmp.path().join(format!("shard{i}"));
        write_shard(&dir, &cfg, shard, &run_on(&cfg, 1, Some(shard)), &git()).expect("shard");
        dirs.push(dir);
    }
    let (mcfg, mrun, mgit) = merge_shards(&dirs).expect("merge");
    assert_eq!(mgit, git());
    let merged = PaperFiles::new(&mcfg, &mrun, &mgit).expect("files");
    assert_eq!(deterministic(&merged.files), deterministic(&whole.files));
    // The timing files hold the same rows, in the same order, with other wall times.
    assert_eq!(
        merged.get("timing.csv").map(|t| t.lines().count()),
        whole.get("timing.csv").map(|t| t.lines().count())
    );
    // A shard missing, or given twice.
    let err = merge_shards(&dirs[..1]).expect_err("shard 0 missing");
    assert!(matches!(err, PaperError::Shard { .. }), "{err}");
    assert!(err.to_string().contains("0/2 missing"), "{err}");
    let twice = [dirs[0].clone(), dirs[0].clone()];
    let err = merge_shards(&twice).expect_err("shard given twice");
    assert!(err.to_string().contains("twice"), "{err}");
}

#[test]
fn cli_shard_and_merge_write_the_same_bytes_as_one_run() {
    let tmp = tempfile::tempdir().expect("tmp");
    let config = repo("tests/data/reproduce_small.toml");
    let whole = tmp.path().join("whole");
    let out = run_pcagrasp([
        "experiment".as_ref(),
        config.as_os_str(),
        "--out".as_ref(),
        whole.as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut shard_dirs: Vec<PathBuf> = Vec::new();
    for i in 0..3 {
        let dir = tmp.path().join(format!("s{i}"));
        let spec = format!("{i}/3");
        let out = run_pcagrasp([
            "experiment".as_ref(),
            config.as_os_str(),
            "--shard".as_ref(),
            spec.as_ref(),
            "--out".as_ref(),
            dir.as_os_str(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        shard_dirs.push(dir);
    }
    let merged = tmp.path().join("merged");
    let mut args: Vec<&std::ffi::OsStr> = vec!["merge".as_ref()];
    args.extend(shard_dirs.iter().map(|d| d.as_os_str()));
    args.extend(["--out".as_ref(), merged.as_os_str()]);
    let out = run_pcagrasp(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let strip_timing = |dir: &Path| -> BTreeMap<String, String> {
        read_dir_files(dir)
            .into_iter()
            .filter(|(n, _)| !TIMING_FILES.contains(&n.as_str()))
            .collect()
    };
    // Same git revision on both routes, so metadata.json is compared whole here.
    assert_eq!(strip_timing(&merged), strip_timing(&whole));
    // --shard without --out, a bad shard and a non-reproduction config are exit 2.
    let bad = run_pcagrasp([
        "experiment".as_ref(),
        config.as_os_str(),
        "--shard".as_ref(),
        "3/3".as_ref(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let bad = run_pcagrasp([
        "experiment".as_ref(),
        config.as_os_str(),
        "--shard".as_ref(),
        "0/3".as_ref(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--out"));
}

/// The config text of `experiments/NAME.toml` with `edit` applied, parsed as that file.
fn edited(name: &str, edit: impl Fn(&str) -> String) -> Result<PaperConfig, PaperError> {
    let file = repo(&format!("experiments/{name}.toml"));
    let text = std::fs::read_to_string(&file).expect("config exists");
    PaperConfig::from_toml_str(&edit(&text), &file)
}

#[test]
fn every_reproduce_config_is_valid() {
    for name in pcagrasp::experiment::paper::REPRODUCE_CONFIGS {
        let cfg = edited(name, str::to_string).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(cfg.seeded_views >= 10, "{name}: at least 10 seeded views");
        assert_eq!(cfg.selection, "paper", "{name}");
        assert!(cfg.objects.iter().all(|o| !o.views.is_empty()), "{name}");
    }
}

#[test]
fn config_errors_name_the_file_and_the_key() {
    // A misspelt key, top level, in an object, in a view, in the planner table.
    for (from, to, key) in [
        ("seeded_views = 10", "seeded_view = 10", "seeded_view"),
        (
            "paper_xoy_rad = 0.108467",
            "paper_xoy = 0.108467",
            "paper_xoy",
        ),
        (
            "elevation_deg = 35, distance_m",
            "elevation = 35, distance_m",
            "elevation",
        ),
        (
            "max_xoy_angle_rad = 3.1",
            "max_xoy_angle = 3.1",
            "planner.max_xoy_angle",
        ),
    ] {
        let err = edited("table1", |t| t.replacen(from, to, 1)).expect_err(key);
        let msg = err.to_string();
        assert!(msg.contains("table1.toml"), "{msg}");
        assert!(msg.contains(key), "{msg}");
    }
    // A missing object file, and bad values: each names its field.
    for (from, to, field) in [
        (
            "objects/cup.toml",
            "objects/no_such_cup.toml",
            "objects[1].file",
        ),
        ("seeded_views = 10", "seeded_views = 0", "seeded_views"),
        (
            "elevation_deg = 35",
            "elevation_deg = 95",
            "objects[0].views[0].elevation_deg",
        ),
        (
            "selection = \"paper\"",
            "selection = \"sideways\"",
            "planner.selection",
        ),
        (
            "max_xoy_angle_rad = 3.141592653589793",
            "max_xoy_angle_rad = -1",
            "planner.max_xoy_angle_rad",
        ),
        ("rig = \"single\"", "rig = \"dual\"\n[unused]", "unused"),
    ] {
        let err = edited("table1", |t| t.replacen(from, to, 1)).expect_err(field);
        let msg = err.to_string();
        assert!(msg.contains("table1.toml"), "{msg}");
        assert!(msg.contains(field), "{field}: {msg}");
    }
    // From the command line: exit 2, the message on stderr.
    let tmp = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(repo("experiments/table1.toml")).expect("config");
    let file = repo("experiments").join(".table1_misspelt_test.toml");
    std::fs::write(&file, text.replacen("noise = false", "nois = false", 1)).expect("write");
    let out = run_pcagrasp([
        "experiment".as_ref(),
        file.as_os_str(),
        "--out".as_ref(),
        tmp.path().as_os_str(),
    ]);
    let _ = std::fs::remove_file(&file);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("nois") && stderr.contains(".table1_misspelt_test.toml"),
        "{stderr}"
    );
}

#[test]
fn table1_runs_at_reduced_seeds() {
    let cfg = edited("table1", |t| {
        t.replacen("seeded_views = 10", "seeded_views = 2", 1)
    })
    .expect("valid");
    let run = run_on(&cfg, 2, None);
    assert_eq!(run.rows.len(), 4 * 3);
    let files = PaperFiles::new(&cfg, &run, &git()).expect("files");
    let table = files.get("table.md").expect("table.md");
    for v in [
        "0.108467",
        "0.797198",
        "0.0446418",
        "0.000365332",
        "2.185",
        "1.56499",
    ] {
        assert!(table.contains(v), "paper value {v} missing:\n{table}");
    }
    assert!(table.contains("viewpoint change (Sec. II.C)"), "{table}");
    assert!(table.contains("physics success"), "{table}");
    // Every row executed in physics; the oatmeal box took the viewpoint change.
    assert!(run.rows.iter().all(|r| r.physics_ran()));
    for r in run.rows.iter().filter(|r| r.object == "Oatmeal box") {
        assert_eq!(
            r.strategy,
            pcagrasp::experiment::paper::Strategy::ViewpointChange,
            "{r:?}"
        );
    }
    // The water bottle, seen side-on from the paper view, is grasped (README: across its
    // 6.6 cm diameter from any side).
    let bottle = run
        .rows
        .iter()
        .find(|r| r.object == "Water bottle" && r.view == "paper")
        .expect("row");
    assert_eq!(bottle.status, GraspStatus::Ok);
    let w = bottle.width_mm.expect("width");
    assert!((55.0..80.0).contains(&w), "width {w} mm");
}

fn view(theta: f64, dz_m: Option<f64>) -> ViewReport {
    ViewReport {
        theta_rad: Some(theta),
        camera: [0.5, 0.0, 0.4],
        status: if dz_m.is_some() {
            GraspStatus::Ok
        } else {
            GraspStatus::NoGrasp
        },
        failure: None,
        xoy_angle: dz_m.map(|_| 0.01),
        xoz_dz: dz_m,
        width: dz_m.map(|_| 0.06),
        position: dz_m.map(|_| [0.0, 0.0, 0.1]),
        points: 1000,
        look_at: None,
        next_view: None,
        no_next_view: None,
    }
}

#[test]
fn fig27_plots_hand_built_virtual_views_with_both_minima() {
    let cfg = PaperConfig::load(&repo("experiments/fig27.toml")).expect("valid");
    let row = Row {
        object_index: 0,
        object: "Spray bottle".into(),
        view_index: 0,
        view: "paper".into(),
        seed: 1,
        strategy: pcagrasp::experiment::paper::Strategy::VirtualViews,
        camera_x_m: 0.5,
        camera_y_m: 0.0,
        camera_z_m: 0.4,
        scanned_points: 5000,
        points: 3000,
        status: GraspStatus::Ok,
        failure: String::new(),
        xoy_rad: Some(0.01),
        xoz_mm: Some(0.4),
        width_mm: Some(60.0),
        height_mm: Some(100.0),
        num_candidates: 6,
        physics_status: "success".into(),
        physics_success: true,
        slip_mm: Some(1.0),
        slip_angle_rad: Some(0.01),
    };
    // ΔZ per θ_i, smallest at i = 2; i = 4 gave no grasp.
    let dz = [
        Some(3e-3),
        Some(2e-3),
        Some(0.4e-3),
        Some(1e-3),
        None,
        Some(5e-3),
    ];
    let views: Vec<ViewReport> = dz
        .iter()
        .enumerate()
        .map(|(i, d)| view(0.2 * i as f64, *d))
        .collect();
    let curve = CurvePoint::from_views(&row, &views);
    assert_eq!(curve.len(), 6);
    assert_eq!(curve[2].xoz_mm, Some(0.4));
    assert_eq!(curve[4].xoz_mm, None);
    let run = PaperRun {
        rows: vec![row],
        curve,
        timing: Vec::new(),
    };
    let files = PaperFiles::new(&cfg, &run, &git()).expect("files");
    let svg = files.get("fig27.svg").expect("fig27.svg");
    assert!(svg.contains("our minimum: index 2"), "{svg}");
    assert!(svg.contains("paper's minimum: index 4"), "{svg}");
    assert_eq!(svg.matches("<polyline").count(), 1);
    let table = files.get("table.md").expect("table.md");
    assert!(table.contains("virtual viewpoints (Sec. V)"), "{table}");
    assert!(!table.contains("not yet available"), "{table}");
    // A trial physics marks invalid is no verdict: left out of the success rate, and said.
    let mut invalid = run.clone();
    invalid.rows[0].physics_status = "invalid".into();
    invalid.rows[0].physics_success = false;
    let files = PaperFiles::new(&cfg, &invalid, &git()).expect("files");
    let table = files.get("table.md").expect("table.md");
    assert!(table.contains("1 invalid trials left out"), "{table}");
    assert!(!table.contains("0/1"), "{table}");
    // With no views (the planner as it is), the figure says there is no data.
    let empty = PaperRun {
        curve: Vec::new(),
        ..run.clone()
    };
    let files = PaperFiles::new(&cfg, &empty, &git()).expect("files");
    assert!(files.get("fig27.svg").expect("svg").contains("no data"));
}
