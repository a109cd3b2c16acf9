//! Unit tests of [`super`] (`runner`).

use super::*;

#[test]
fn trial_seeds_differ_and_are_pinned() {
    let mut seen = std::collections::HashSet::new();
    for o in 0..20 {
        for v in 0..20 {
            assert!(seen.insert(trial_seed(42, o, v)), "collision at ({o}, {v})");
        }
    }
    assert_ne!(trial_seed(42, 0, 1), trial_seed(42, 1, 0));
    assert_ne!(trial_seed(42, 0, 0), trial_seed(43, 0, 0));
    // The published SplitMix64 stream seeded with 0 starts 0xe220a8397b1dcdaf.
    assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
    // The seed column of results/physics_validation/trials.csv (base seed 2017, first
    // object, viewpoints 0 and 1).
    assert_eq!(trial_seed(2017, 0, 0), 14_283_996_435_495_092_403);
    assert_eq!(trial_seed(2017, 0, 1), 5_308_039_488_905_144_878);
}

#[test]
fn viewpoints_lie_in_the_sampler_ranges() {
    let s = ViewpointSampler::default();
    let target = Point3::new(0.0, 0.0, 0.1);
    for v in 0..50 {
        let eye = viewpoint_for(trial_seed(1, 0, v), target, &s).expect("valid sampler");
        let d = (eye - target).norm();
        assert!(d >= s.min_distance_m - 1e-12 && d <= s.max_distance_m + 1e-12);
        let el = ((eye.z - target.z) / d).asin();
        assert!(el >= s.min_elevation_rad - 1e-9 && el <= s.max_elevation_rad + 1e-9);
    }
}
