//! Simulated scans through the planner: the noisy head camera of the dual
//! rig sees the table 1.3–1.6 m away (σ_z ≈ 3–5 mm); the table must still be
//! recognised and removed whole, so the fused cloud plans on the object.
//! Regression: the support test once kept such a table (noise and the
//! table's front edge voted "object face"), and the table became the object.

mod common;

use pcagrasp::objects::load_object;
use pcagrasp::planner::{GraspStatus, PlannerParams, plan};
use pcagrasp::sensor::{ObjectScan, RigKind, ScanParams, scan_object};

#[test]
fn noisy_dual_rig_removes_the_far_table_and_grasps_the_bottle() {
    let bottle = load_object(&common::object_file("water_bottle")).expect("the bottle loads");
    for seed in 0..3 {
        let params = ScanParams {
            rig: RigKind::Dual,
            seed,
            ..Default::default()
        };
        let ObjectScan::Dual(scan) = scan_object(&bottle, &params).expect("scans") else {
            panic!("asked for the dual rig");
        };
        for (name, cloud) in [("head", &scan.head), ("fused", &scan.fused_in_world)] {
            let out = plan(cloud, &PlannerParams::default()).expect("plans");
            let g = &out.grasp;
            let plane = g
                .support_plane
                .as_ref()
                .unwrap_or_else(|| panic!("seed {seed} {name}: table kept"));
            assert!(plane.normal[2] > 0.99, "seed {seed} {name}: {plane:?}");
            let cluster = g.cluster.as_ref().expect("an object");
            let size: Vec<f64> = (0..3).map(|i| cluster.max[i] - cluster.min[i]).collect();
            assert!(
                size.iter().all(|s| *s < 0.25),
                "seed {seed} {name}: cluster {size:?}"
            );
            if name == "fused" {
                assert_eq!(g.status, GraspStatus::Ok, "seed {seed}: {:?}", g.failure);
                let width = g.width.unwrap();
                assert!((width - 0.066).abs() < 0.01, "seed {seed}: width {width}");
            }
        }
    }
}
