//! README "Speed": the first plan of a fresh process ("cold": allocation and
//! page faults), which criterion cannot see (it times one process, warm).
//!
//! Writes the five scenes of `benches/plan_scene.rs` (`benches/common/scene.rs`)
//! as world-frame binary PCD files with `f64` coordinates (the bench's points
//! bit for bit) into `$CARGO_TARGET_TMPDIR/plan_cold/`, then runs
//! `pcagrasp plan FILE --repeat 20 --param filter.voxel.voxel_size_m=0.002`
//! as that many fresh processes per scene and prints, per scene, the median
//! of their `millis_cold` (the first plan, file reading excluded) and of
//! their `millis` (each process's median of 20 warm plans).
//!
//! Environment:
//! - `PLAN_COLD_RUNS`: processes per scene and binary (default 21);
//! - `PCAGRASP_BIN`: the binary to time (default: this build's `pcagrasp`);
//! - `PCAGRASP_BASELINE_BIN`: a second binary (e.g. a copy of an older build),
//!   run alternately with the first on the same files, so that both see the
//!   same machine load; the ratio of the medians is printed.
//!
//! Run: `cargo bench --bench plan_cold`.

#[path = "common/scene.rs"]
mod scene;

use std::path::{Path, PathBuf};
use std::process::Command;

use pcagrasp::cloud::filter::{FilterOrder, FilterParams};
use pcagrasp::cloud::io::{PcdEncoding, Scalar, write_pcd_with};
use pcagrasp::planner::repeat::median;

/// The cold and warm figures of one process, milliseconds.
struct Run {
    cold: f64,
    warm: f64,
}

fn run_once(bin: &Path, file: &Path) -> Run {
    let voxel = format!("filter.voxel.voxel_size_m={}", scene::VOXEL_M);
    let out = Command::new(bin)
        .arg("plan")
        .arg(file)
        .args(["--repeat", "20", "--param", &voxel])
        .output()
        .unwrap_or_else(|e| panic!("running {}: {e}", bin.display()));
    // Exit 0 is a grasp, 1 a no_grasp (the oatmeal box is too wide); both print the JSON.
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{} plan {}: {:?}\n{}",
        bin.display(),
        file.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("grasp JSON");
    let field = |name: &str| {
        json[name]
            .as_f64()
            .unwrap_or_else(|| panic!("{} printed no {name}", bin.display()))
    };
    Run {
        cold: field("millis_cold"),
        warm: field("millis"),
    }
}

fn main() {
    let runs: usize = std::env::var("PLAN_COLD_RUNS")
        .ok()
        .map(|s| s.parse().expect("PLAN_COLD_RUNS: a count"))
        .unwrap_or(21);
    let bin = std::env::var_os("PCAGRASP_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_pcagrasp")));
    let baseline = std::env::var_os("PCAGRASP_BASELINE_BIN").map(PathBuf::from);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("plan_cold");
    std::fs::create_dir_all(&dir).expect("scene folder");
    let params = scene::planner_params();
    // The scenes are sized (object scale) under the paper's step 1 order, so that every
    // build, whatever its default order, plans the same clouds.
    let scenes = scene::scenes(&FilterParams {
        order: FilterOrder::Paper,
        ..params.filter.clone()
    });
    eprintln!(
        "{runs} processes per scene and binary; binary {}{}",
        bin.display(),
        baseline
            .as_ref()
            .map(|b| format!(", baseline {}", b.display()))
            .unwrap_or_default()
    );
    for s in &scenes {
        let file = dir.join(format!("{}.pcd", s.name));
        write_pcd_with(&file, &s.cloud(), PcdEncoding::Binary, Scalar::F64).expect("write");
        let (mut new, mut old) = (Vec::new(), Vec::new());
        for _ in 0..runs {
            new.push(run_once(&bin, &file));
            if let Some(b) = &baseline {
                old.push(run_once(b, &file));
            }
        }
        let cold = |v: &[Run]| median(&mut v.iter().map(|r| r.cold).collect::<Vec<_>>());
        let warm = |v: &[Run]| median(&mut v.iter().map(|r| r.warm).collect::<Vec<_>>());
        let mut line = format!(
            "{:<24} cold median {:>7.3} ms, warm median {:>7.3} ms",
            s.name,
            cold(&new),
            warm(&new)
        );
        if baseline.is_some() {
            line += &format!(
                "; baseline cold {:>7.3} ms, warm {:>7.3} ms; new/baseline cold {:.3}, warm {:.3}",
                cold(&old),
                warm(&old),
                cold(&new) / cold(&old),
                warm(&new) / warm(&old)
            );
        }
        println!("{line}");
    }
    println!("scene files in {}", dir.display());
}
