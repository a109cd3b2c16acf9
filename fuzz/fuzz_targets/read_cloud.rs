//! Feeds arbitrary bytes to the PCD, PLY and XYZ parsers: any input must give
//! `Ok` or a `CloudError`, never a panic, and an `Ok` cloud holds only
//! finite points whose count adds up with the report.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use pcagrasp::cloud::io::{parse_pcd, parse_ply, parse_xyz};

fuzz_target!(|data: &[u8]| {
    for result in [
        parse_pcd(data, Path::new("fuzz.pcd")),
        parse_ply(data, Path::new("fuzz.ply")),
        parse_xyz(data, Path::new("fuzz.xyz")),
    ] {
        if let Ok((cloud, report)) = result {
            assert!(cloud.points.iter().all(|p| p.coords.iter().all(|c| c.is_finite())));
            assert_eq!(cloud.len() + report.num_non_finite, report.num_points_in_file);
        }
    }
});
