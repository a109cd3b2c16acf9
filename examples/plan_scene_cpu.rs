//! Temporary probe: per-iteration minimum wall time of filter + plan on the
//! `plan_scene` bench scenes (robust to other processes' load).
#[path = "../benches/common/scene.rs"]
mod scene;

use std::time::Instant;

use pcagrasp::planner::{plan, plan_object};

fn main() {
    let iters: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(50);
    let pp = scene::planner_params();
    let fp = pp.filter.clone();
    let t = Instant::now();
    let scenes = scene::scenes(&fp);
    eprintln!("built in {:.1} s", t.elapsed().as_secs_f64());
    for s in &scenes {
        let cloud = s.cloud();
        let first = plan(&cloud, &pp).expect("finite");
        let out = first.filter.clone().expect("filtered");
        let up = out.plane.expect("table").plane.normal;
        let plan1 = first;
        let mut stage_min: Vec<(String, f64)> = Vec::new();
        let mut whole = Vec::new();
        let mut iso = Vec::new();
        for _ in 0..iters {
            let t = Instant::now();
            let p = plan(&cloud, &pp).expect("finite");
            whole.push(t.elapsed().as_secs_f64() * 1e3);
            for (k, st) in p.grasp.stages.iter().enumerate() {
                if stage_min.len() <= k {
                    stage_min.push((st.name.clone(), f64::INFINITY));
                }
                stage_min[k].1 = stage_min[k].1.min(st.millis);
            }
            std::hint::black_box(p);
            let t = Instant::now();
            let p = plan_object(&out.object, &s.camera, &up, &pp).expect("finite");
            iso.push(t.elapsed().as_secs_f64() * 1e3);
            std::hint::black_box(p);
        }
        whole.sort_by(f64::total_cmp);
        iso.sort_by(f64::total_cmp);
        println!(
            "{:<24} scale {:.2} raw {:>6} object {:>6} status {:?} {:?} width {:?} | whole min {:.3} med {:.3} ms | iso min {:.3} med {:.3} ms",
            s.name,
            s.scale,
            s.points.len(),
            out.object.len(),
            plan1.grasp.status,
            plan1.grasp.failure,
            plan1.grasp.width.map(|w| (w * 1e3).round() / 1e3),
            whole[0],
            whole[iters / 2],
            iso[0],
            iso[iters / 2]
        );
        if std::env::var_os("STAGES").is_some() {
            for (name, m) in &stage_min {
                println!("    {name:<16} min {m:>8.3} ms");
            }
        }
    }
}
