//! A slice of the soak (README "Soak"): random friction (0.2–1.0) and grip force (5–60 N)
//! on planned grasps, with no NaN, no body leaving the scene, every trial a verdict, and the
//! same trials on 1 and 2 threads. The full 10 000-trial soak and its 100 ms budget are a
//! documented command (`pcagrasp soak`), not a timed test.

mod common;

use common::repo_path as repo;

use pcagrasp::experiment::Experiment;
use pcagrasp::experiment::soak::{SoakParams, SoakRecord, run_soak, summarize_soak};

fn soak_on(threads: usize) -> Vec<SoakRecord> {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = format!(
        "name = \"soak_slice\"\nobjects = [{:?}, {:?}, {:?}]\nviewpoints_per_object = 2\nseed = 3\n\
         [trial]\nhold_time_s = 0.2\nshake_time_s = 0.5\n",
        repo("objects/wine_glass.toml"),
        repo("objects/mustard_bottle.toml"),
        repo("objects/shampoo_bottle.toml"),
    );
    let file = dir.path().join("soak_slice.toml");
    std::fs::write(&file, text).expect("temp dir is writable");
    let exp = Experiment::load(&file).expect("valid config");
    let p = SoakParams {
        num_trials: 24,
        seed: 2017,
        ..SoakParams::default()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| run_soak(&exp, &p)).expect("soak runs").1
}

#[test]
fn soak_slice_stays_a_measurement() {
    let records = soak_on(2);
    assert_eq!(records.len(), 24);
    let s = summarize_soak(&records);
    assert_eq!(
        s.non_finite,
        0,
        "NaN in {:?}",
        records.iter().find(|r| r.error.is_some())
    );
    assert_eq!(
        s.left_scene,
        0,
        "escaped: {:?}",
        records.iter().find(|r| r.left_scene())
    );
    for r in &records {
        assert!(r.status.is_some(), "trial {} has no verdict", r.trial);
        assert!((0.2..=1.0).contains(&r.friction), "friction {}", r.friction);
        assert!((5.0..=60.0).contains(&r.force_n), "force {}", r.force_n);
        assert!(r.steps > 0, "trial {} simulated nothing", r.trial);
        assert!(r.max_body_distance_m > 0.0 && r.max_body_distance_m.is_finite());
    }
    // The draws spread over the ranges (not one value repeated).
    let lo = records
        .iter()
        .map(|r| r.force_n)
        .fold(f64::INFINITY, f64::min);
    let hi = records.iter().map(|r| r.force_n).fold(0.0, f64::max);
    assert!(hi - lo > 25.0, "forces {lo}..{hi}");

    // Same trials, same verdicts on one thread (times aside).
    let one = soak_on(1);
    let key = |r: &SoakRecord| {
        (
            r.trial,
            r.object.clone(),
            r.friction,
            r.force_n,
            r.status,
            r.steps,
            r.max_body_distance_m,
        )
    };
    assert_eq!(
        records.iter().map(key).collect::<Vec<_>>(),
        one.iter().map(key).collect::<Vec<_>>()
    );
}
