//! One full physics trial (README "Physics trial protocol"): the centred side grasp of a
//! 6 x 6 x 12 cm, 0.3 kg box with our URDF gripper and the default protocol (about 5.5 s
//! simulated). Target: under 15 ms on the 2-core machine (not met: README "Speed").
//!
//! And one trial on a scanned hull: the YCB tomato soup can (one convex hull of its 16k
//! scan) with a grasp planned by `experiments/physics_validation.toml` restricted to it
//! (single rig, paper selection): of its viewpoints whose fingers press into the hull past
//! the exact depth's threshold (`sim::depth` then runs on most steps), the one with the
//! longest trial (a whole protocol, since the trial ends early once the can leaves the slip
//! limits); the slowest trials of the soak are like it (README "Speed").

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use std::path::Path;

use pcagrasp::experiment::{Experiment, RawExperiment, run_experiment};
use pcagrasp::geom::Isometry3;
use pcagrasp::objects::load_object;
use pcagrasp::sim::fixtures::box_object;
use pcagrasp::sim::{Gripper, TrialParams, TrialStatus, run_trial};

/// Nanoseconds this thread has spent on a CPU (Linux `/proc/thread-self/schedstat`), to tell
/// the trial's own cost from waiting for a core on a shared machine.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Wall and on-CPU milliseconds per trial over `n` runs.
fn cpu_and_wall_ms(n: u32, mut f: impl FnMut()) -> (f64, Option<f64>) {
    let cpu0 = thread_cpu_ns();
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        f();
    }
    let wall = t0.elapsed().as_secs_f64() * 1e3 / n as f64;
    let cpu = match (cpu0, thread_cpu_ns()) {
        (Some(a), Some(b)) => Some((b - a) as f64 / 1e6 / n as f64),
        _ => None,
    };
    (wall, cpu)
}

fn bench_trial(c: &mut Criterion) {
    let gripper = Gripper::from_urdf(Gripper::default_urdf_path()).expect("our gripper loads");
    let object = box_object([0.06, 0.06, 0.12], 0.3, 0.8);
    let grasp = common::contract_grasp([0.0, 0.0, 0.06], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], 0.06);
    let params = TrialParams::default();
    let first =
        run_trial(&object, &Isometry3::identity(), &grasp, &gripper, &params).expect("trial runs");
    assert_eq!(first.status, TrialStatus::Success, "{}", first.reason);
    eprintln!(
        "trial: {} steps, {:.2} s simulated, slip {:.4} m, penetration {:.5} m",
        first.steps,
        first.simulated_time_s,
        first.slip_m.unwrap_or(f64::NAN),
        first.max_penetration_m.unwrap_or(f64::NAN)
    );
    let (wall, cpu) = cpu_and_wall_ms(10, || {
        run_trial(&object, &Isometry3::identity(), &grasp, &gripper, &params).expect("trial runs");
    });
    eprintln!("default: {wall:.1} ms wall, {cpu:.1?} ms on-CPU per trial");
    c.bench_function("trial_box_centred", |b| {
        b.iter(|| {
            run_trial(&object, &Isometry3::identity(), &grasp, &gripper, &params)
                .expect("trial runs")
        })
    });
    // The same trial without the finger normal check (`sim::contacts`): its cost is the
    // ratio of the two, measured in one run.
    let unchecked = TrialParams {
        finger_normal_check: false,
        ..TrialParams::default()
    };
    c.bench_function("trial_box_centred_unchecked", |b| {
        b.iter(|| {
            run_trial(
                &object,
                &Isometry3::identity(),
                &grasp,
                &gripper,
                &unchecked,
            )
            .expect("trial runs")
        })
    });
    // The coarser alternative: dt 1/120 s with twice the substeps (half the steps and
    // collision passes, the same solver substep length).
    let coarse = TrialParams {
        dt_s: 1.0 / 120.0,
        substeps: 2 * TrialParams::default().substeps,
        ..TrialParams::default()
    };
    let out =
        run_trial(&object, &Isometry3::identity(), &grasp, &gripper, &coarse).expect("trial runs");
    eprintln!(
        "coarse trial: {:?}, {} steps, slip {:.4} m, penetration {:.5} m",
        out.status,
        out.steps,
        out.slip_m.unwrap_or(f64::NAN),
        out.max_penetration_m.unwrap_or(f64::NAN)
    );
    let (wall, cpu) = cpu_and_wall_ms(10, || {
        run_trial(&object, &Isometry3::identity(), &grasp, &gripper, &coarse).expect("trial runs");
    });
    eprintln!("coarse: {wall:.1} ms wall, {cpu:.1?} ms on-CPU per trial");
    c.bench_function("trial_box_centred_dt120", |b| {
        b.iter(|| {
            run_trial(&object, &Isometry3::identity(), &grasp, &gripper, &coarse)
                .expect("trial runs")
        })
    });
}

/// `experiments/physics_validation.toml` on the soup can alone, one arm: the deep-contact
/// trial of [`bench_soup_can`] is one of its viewpoints.
const SOUP_CAN_EXPERIMENT: &str = r#"
name = "soup_can_bench"
objects = ["../objects/tomato_soup_can.toml"]
viewpoints_per_object = 10
seed = 2017
rigs = ["single"]
selections = ["paper"]
noise = true
gripper_urdf = "../objects/grippers/parallel_jaw.urdf"
[viewpoints]
min_distance_m = 0.5
max_distance_m = 0.8
min_elevation_deg = 20
max_elevation_deg = 60
"#;

fn bench_soup_can(c: &mut Criterion) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/soup_can.toml");
    let raw = RawExperiment::from_toml_str(SOUP_CAN_EXPERIMENT, &file).expect("config parses");
    let exp = Experiment::try_from(raw).expect("config is valid");
    let results = run_experiment(&exp).expect("experiment runs");
    // Deep contact: a manifold deeper than the exact depth's threshold (0.5 mm); the longest
    // such trial, the lower viewpoint on a tie.
    let record = results
        .records
        .iter()
        .filter(|r| r.outcome.max_contact_depth_m.unwrap_or(0.0) > 5e-4)
        .max_by_key(|r| (r.outcome.steps, std::cmp::Reverse(r.viewpoint)))
        .expect("a deep-contact trial");
    let object = load_object(&exp.objects[0]).expect("the soup can loads");
    let gripper = Gripper::from_urdf(&exp.gripper_urdf).expect("our gripper loads");
    let out = &record.outcome;
    eprintln!(
        "soup can, viewpoint {}: {:?}, {} steps, penetration {:.5} m, manifold depth {:.5} m",
        record.viewpoint,
        out.status,
        out.steps,
        out.max_penetration_m.unwrap_or(f64::NAN),
        out.max_contact_depth_m.unwrap_or(f64::NAN)
    );
    let run = || {
        run_trial(
            &object,
            &Isometry3::identity(),
            &record.grasp,
            &gripper,
            &exp.trial,
        )
        .expect("trial runs")
    };
    let (wall, cpu) = cpu_and_wall_ms(3, || {
        run();
    });
    eprintln!("soup can: {wall:.1} ms wall, {cpu:.1?} ms on-CPU per trial");
    c.bench_function("trial_soup_can_deep", |b| b.iter(run));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench_trial
}
criterion_group! {
    name = soup_can;
    config = Criterion::default().sample_size(10);
    targets = bench_soup_can
}
criterion_main!(benches, soup_can);
