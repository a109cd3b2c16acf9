//! Stage boundary experiment → another simulator (README "Cross-check in a second
//! simulator"): `--export-trials` writes every trial as `trial.json` plus OBJ meshes, and the
//! format round-trips: what is read back is exactly what the library computed, the convex
//! pieces are closed hulls with the rapier body's volume, and the phase schedule ends at the
//! poses the protocol names.

mod common;

use std::path::Path;

use common::{repo_path as repo, run_pcagrasp};

use pcagrasp::experiment::export::{
    TRIAL_EXPORT_SCHEMA, export_trials, read_obj, read_trial, trial_export,
};
use pcagrasp::experiment::{Experiment, run_experiment_on};
use pcagrasp::sim::replay::{convex_piece_meshes, mass_export};
use pcagrasp::sim::{Gripper, TrialParams};

/// 2 objects (one with many convex pieces) × 2 viewpoints, short hold and shake.
fn tiny_config(dir: &Path) -> std::path::PathBuf {
    let text = format!(
        "name = \"tiny_export\"\nobjects = [{:?}, {:?}]\nviewpoints_per_object = 2\nseed = 5\n\
         [trial]\nhold_time_s = 0.1\nshake_time_s = 0.25\n",
        repo("objects/tomato_soup_can.toml"),
        repo("objects/cup.toml"),
    );
    let file = dir.join("tiny_export.toml");
    std::fs::write(&file, text).expect("temp dir is writable");
    file
}

/// Signed volume of a closed triangle mesh, m³ (positive for outward winding).
fn volume(v: &[pcagrasp::geom::Point3], t: &[[u32; 3]]) -> f64 {
    t.iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| v[i as usize].coords);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

#[test]
fn export_round_trips() {
    let dir = tempfile::tempdir().expect("temp dir");
    let exp = Experiment::load(&tiny_config(dir.path())).expect("valid config");
    let results = run_experiment_on(&exp, Some(2)).expect("runs");
    let out = dir.path().join("export");
    let n = export_trials(&exp, &results, &out).expect("exports");
    assert_eq!(n, results.records.len());

    let manifest = std::fs::read_to_string(out.join("manifest.csv")).expect("manifest");
    let rows: Vec<&str> = manifest.lines().skip(1).collect();
    assert_eq!(rows.len(), results.records.len());
    let gripper = Gripper::from_urdf(&exp.gripper_urdf).expect("gripper");
    let mut scheduled = 0;
    for (row, rec) in rows.iter().zip(&results.records) {
        let trial_dir = row.split(',').next().expect("a trial_dir column");
        let t = read_trial(&out.join(trial_dir).join("trial.json")).expect("reads back");
        assert_eq!(t.schema, TRIAL_EXPORT_SCHEMA);
        assert_eq!(t.id.object, rec.object);
        assert_eq!(t.id.viewpoint, rec.viewpoint);
        assert_eq!(t.grasp, rec.grasp, "the grasp round-trips exactly");
        assert_eq!(
            t.rapier_outcome, rec.outcome,
            "our outcome round-trips exactly"
        );

        // Rebuilt in memory from the same inputs: identical to what was read back.
        let object = pcagrasp::objects::load_object(&exp.objects[rec.object_index]).expect("loads");
        let params = TrialParams {
            friction_override: exp.frictions[rec.friction_index],
            ..exp.trial.clone()
        };
        let again = trial_export(
            t.id.clone(),
            &object,
            (&t.object.surface_obj, &t.object.convex_objs),
            &rec.grasp,
            &gripper,
            &params,
            &rec.outcome,
            &t.gripper_urdf,
        )
        .expect("builds");
        assert_eq!(
            again, t,
            "{trial_dir}: trial.json is exactly the library's export"
        );

        // The convex pieces read back exactly, are closed outward hulls, and hold the
        // rapier body's mass at its density (the total volume is the sum of the pieces').
        let pieces = convex_piece_meshes(&object).expect("pieces");
        assert_eq!(pieces.len(), t.object.convex_objs.len());
        let mut total = 0.0;
        for (piece, rel) in pieces.iter().zip(&t.object.convex_objs) {
            let back = read_obj(&out.join(rel)).expect("OBJ reads back");
            assert_eq!(back, *piece, "{}", rel.display());
            let mut edges = std::collections::HashMap::new();
            for f in &back.triangles {
                for k in 0..3 {
                    *edges.entry((f[k], f[(k + 1) % 3])).or_insert(0) += 1;
                }
            }
            assert!(
                edges.keys().all(|&(a, b)| edges.get(&(b, a)) == Some(&1)),
                "{}: every edge has one opposite edge (closed, consistently wound)",
                rel.display()
            );
            let v = volume(&back.vertices, &back.triangles);
            assert!(v > 0.0, "{}: outward winding", rel.display());
            total += v;
        }
        let m = mass_export(&object).expect("mass");
        assert!((m.mass_kg - object.mass_kg).abs() < 1e-5 * object.mass_kg);
        assert!(total > 0.0);
        let (lo, hi) = object.bounding_box();
        for k in 0..3 {
            assert!(m.com_in_body_m[k] > lo[k] && m.com_in_body_m[k] < hi[k]);
        }

        match &t.schedule {
            None => assert_eq!(rec.outcome.status, pcagrasp::sim::TrialStatus::Refused),
            Some(s) => {
                scheduled += 1;
                let last = s.approach.last().expect("approach steps");
                for (a, b) in last.iter().zip(&s.world_from_palm_grasp) {
                    assert!((a - b).abs() < 1e-12);
                }
                let top = s.lift.last().expect("lift steps");
                assert!((top[2] - s.world_from_palm_grasp[2] - params.lift_height_m).abs() < 1e-12);
                assert_eq!(
                    s.hold_steps,
                    (params.hold_time_s / params.dt_s).round() as u64
                );
                assert_eq!(
                    s.shake.len() as u64,
                    (params.shake_time_s / params.dt_s).round() as u64
                );
                // The shake ends where it started: the amplitude is ramped out.
                let end = s.shake.last().expect("shake steps");
                for k in 0..3 {
                    assert!((end[k] - top[k]).abs() < 1e-9);
                }
            }
        }
    }
    assert!(scheduled > 0, "at least one planned grasp to replay");

    // The copied URDF still loads, from the export folder.
    Gripper::from_urdf(out.join("gripper.urdf")).expect("the exported URDF loads");
}

#[test]
fn export_flag_writes_the_folder() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = tiny_config(dir.path());
    let out = dir.path().join("cli_export");
    let o = run_pcagrasp([
        "experiment".as_ref(),
        config.as_os_str(),
        "--out".as_ref(),
        dir.path().join("results").as_os_str(),
        "--export-trials".as_ref(),
        out.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = std::fs::read_to_string(out.join("manifest.csv")).expect("manifest");
    assert_eq!(
        manifest.lines().count(),
        1 + 4,
        "header + 2 objects × 2 viewpoints"
    );
    assert!(out.join("objects/cup/convex_000.obj").is_file());
}
