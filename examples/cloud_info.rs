//! Prints what `read_cloud` sees in each file named on the command line:
//! counts, format, viewpoint, bounding box (metres) and the read time.
//! `cargo run --example cloud_info -- ../shared/data/clouds/*.pcd`
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for arg in std::env::args().skip(1) {
        let start = std::time::Instant::now();
        let (cloud, report) = pcagrasp::cloud::io::read_cloud(Path::new(&arg))?;
        let elapsed = start.elapsed();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &cloud.points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        println!(
            "{arg}: {} finite of {} ({} non-finite), {:?}, organized {:?}, frame {:?}, pose {:?}",
            cloud.len(),
            report.num_points_in_file,
            report.num_non_finite,
            report.format,
            report.organized,
            cloud.frame,
            cloud.world_from_camera.map(|p| p.to_homogeneous()),
        );
        println!(
            "  box x {:.4}..{:.4} y {:.4}..{:.4} z {:.4}..{:.4}  size {:.4} x {:.4} x {:.4}  read in {:.2} ms",
            lo[0],
            hi[0],
            lo[1],
            hi[1],
            lo[2],
            hi[2],
            hi[0] - lo[0],
            hi[1] - lo[1],
            hi[2] - lo[2],
            elapsed.as_secs_f64() * 1e3
        );
    }
    Ok(())
}
