//! Unit tests of [`super`] (`select`).

use super::*;

fn cand(index: usize, angle: f64, dz: f64, yc: f64) -> Candidate {
    Candidate {
        index,
        first_slot: index,
        num_scanlines: 5,
        y_range: [yc - 0.01, yc + 0.01],
        left_line: SideLine { k: 0.0, b: 0.0 },
        right_line: SideLine { k: 0.0, b: 0.05 },
        xoy_angle: angle,
        width: 0.05,
        centre_x: 0.025,
        num_contacts: [3, 3],
        mean_z: [0.0, dz],
        xoz_dz: dz,
        depth_offset_m: 0.0,
        clears_support: true,
    }
}

/// A single view's context of an upright object 20 cm tall centred on the origin, no table.
fn upright_ctx() -> RobustContext {
    RobustContext {
        up_in_object: Vector3::y(),
        height_range_m: [-0.1, 0.1],
        support_in_object: None,
        gripper_range_m: 0.085,
        finger_pad_height_m: 0.02,
        max_narrowing_slope: None,
    }
}

/// A context with the table `height_m` below the object-frame origin, up = `up`.
fn ctx_with_table(up: Vector3, height_m: f64) -> RobustContext {
    let up = up.normalize();
    RobustContext {
        up_in_object: up,
        height_range_m: [-height_m, 0.1],
        support_in_object: Some(SupportInObject {
            normal: up,
            offset_m: height_m,
        }),
        gripper_range_m: 0.085,
        finger_pad_height_m: 0.02,
        max_narrowing_slope: None,
    }
}

#[test]
fn fingers_that_would_meet_the_table_are_rejected() {
    let robust = RobustParams::default();
    // The approach (object +Z) straight down, or 45° down like a camera looking down
    // on a flat object; the grasp centre 1 mm above the table: even pulled back by
    // `max_pull_back_m` the fingertips stay within `support_clearance_m` of it.
    let down = -Vector3::z();
    let tilted = Vector3::new(0.0, 1.0, -1.0).normalize();
    for (up, name) in [(down, "straight down"), (tilted, "45° down")] {
        let ctx = ctx_with_table(up, 0.001);
        let mut low = vec![cand(0, 0.0, 0.001, 0.0)];
        low[0].mean_z = [0.0, 0.0];
        assign_robust_depths(&mut low, &ctx, &robust);
        assert!(!low[0].clears_support, "{name}");
        assert_eq!(
            select_robust(&low, 0.39, 0.02, &ctx, &robust),
            Err(FailureReason::TableCollision),
            "{name}"
        );
        // The paper's rule does not look at the table.
        assert_eq!(select_best(&low, 0.39, 0.02), Ok(0));
        // 8 cm above the table the fingers clear it, at the full depth offset.
        let ctx = ctx_with_table(up, 0.08);
        assign_robust_depths(&mut low, &ctx, &robust);
        assert!(low[0].clears_support, "{name}");
        assert_eq!(low[0].depth_offset_m, robust.depth_offset_m);
        assert_eq!(select_robust(&low, 0.39, 0.02, &ctx, &robust), Ok(0));
    }
    // Straight down with the table 2 cm below the contacts: the full offset would put
    // the fingertips (1 cm ahead of the centre) on the table; the deepest depth that
    // clears it by 2 mm is 8 mm below the contacts, where the clearance is exactly 2 mm.
    let ctx = ctx_with_table(down, 0.02);
    let mut low = vec![cand(0, 0.0, 0.001, 0.0)];
    low[0].mean_z = [0.0, 0.0];
    assign_robust_depths(&mut low, &ctx, &robust);
    assert!(low[0].clears_support);
    let o = low[0].depth_offset_m;
    assert!((o - 0.008).abs() < 1e-5, "offset {o}");
    let centre = Point3::new(low[0].centre_x, low[0].centre_y(), low[0].depth() + o);
    let clearance = support_clearance(&low[0], &centre, &ctx, &robust);
    assert!(
        clearance >= robust.support_clearance_m && clearance < robust.support_clearance_m + 1e-5,
        "clearance {clearance} at offset {o}"
    );
    // Sideways approach (up = object +Y): the fingertips stay level with the centre,
    // so only the palm's half-height (2 cm) matters.
    let ctx = ctx_with_table(Vector3::y(), 0.025);
    let mut side = vec![cand(0, 0.0, 0.001, 0.0)];
    assign_robust_depths(&mut side, &ctx, &robust);
    assert!(side[0].clears_support);
    let ctx = ctx_with_table(Vector3::y(), 0.02);
    assign_robust_depths(&mut side, &ctx, &robust);
    assert!(!side[0].clears_support);
    // Without a support plane nothing is rejected.
    let mut free = ctx;
    free.support_in_object = None;
    assign_robust_depths(&mut side, &free, &robust);
    assert!(side[0].clears_support);
}

#[test]
fn robust_prefers_the_middle_and_finger_room() {
    let robust = RobustParams::default();
    let ctx = upright_ctx();
    let mut c = vec![
        cand(0, 0.001, 0.001, -0.09), // smallest angle, but 1 cm above the bottom
        cand(1, 0.02, 0.001, 0.04),
        cand(2, 0.03, 0.001, -0.02), // nearest the centroid
        cand(3, 0.0005, 0.001, 0.0), // at the centroid but too wide for finger room
    ];
    c[3].width = 0.08;
    assign_robust_depths(&mut c, &ctx, &robust);
    assert_eq!(select_best(&c, 0.39, 0.02), Ok(3));
    assert_eq!(select_robust(&c, 0.39, 0.02, &ctx, &robust), Ok(2));
    // Steps 6–7 fail the same way under both rules.
    assert_eq!(
        select_robust(&c, 0.0001, 0.02, &ctx, &robust),
        Err(FailureReason::UnbalancedXoy)
    );
}

#[test]
fn two_camera_views_prefer_windows_that_do_not_narrow_upward() {
    let robust = RobustParams::default();
    let single = upright_ctx();
    let dual = RobustContext {
        max_narrowing_slope: Some(0.15),
        ..single
    };
    let lying = RobustContext {
        up_in_object: Vector3::x(),
        ..dual
    };
    // Nearest the centroid, but 4 mm narrower at the top of its 2 cm window (slope −0.2).
    let mut c = vec![cand(0, 0.001, 0.001, 0.0), cand(1, 0.001, 0.001, 0.03)];
    c[0].right_line.k = -0.2;
    assign_robust_depths(&mut c, &dual, &robust);
    assert_eq!(missed_preferences(&c[0], &single, &robust), 0);
    assert_eq!(missed_preferences(&c[0], &dual, &robust), 1);
    assert_eq!(missed_preferences(&c[0], &lying, &robust), 0);
    assert_eq!(select_robust(&c, 0.39, 0.02, &single, &robust), Ok(0));
    assert_eq!(select_robust(&c, 0.39, 0.02, &dual, &robust), Ok(1));
    // Widening upward, or narrowing within the slope, is no miss.
    c[0].right_line.k = 0.1;
    assert_eq!(missed_preferences(&c[0], &dual, &robust), 0);
    c[0].right_line.k = -0.1;
    assert_eq!(missed_preferences(&c[0], &dual, &robust), 0);
}

#[test]
fn window_length_spans_the_pad() {
    assert_eq!(window_len(0.02, 0.005), 5);
    assert_eq!(window_len(0.02, 0.006), 4);
    assert_eq!(window_len(0.001, 0.005), 2);
}

#[test]
fn selection_order_and_failures() {
    let c = vec![
        cand(0, 0.10, 0.001, 0.0),
        cand(1, 0.02, 0.004, 0.05),
        cand(2, 0.02 + 1e-12, 0.002, 0.06),
        cand(3, 0.02, 0.002, -0.03),
        cand(4, 0.001, 0.02, 0.0),
    ];
    // 4 has the smallest angle but fails ΔZ; 1, 2, 3 tie on angle; 2 and 3
    // tie on ΔZ; 3 is nearer the centroid.
    assert_eq!(select_best(&c, 0.39, 0.005), Ok(3));
    assert_eq!(
        select_best(&c, 0.0001, 0.005),
        Err(FailureReason::UnbalancedXoy)
    );
    assert_eq!(
        select_best(&c, 0.39, 0.0005),
        Err(FailureReason::UnbalancedXoz)
    );
    assert_eq!(select_best(&[], 0.39, 0.005), Err(FailureReason::TooWide));
    // Infinite ΔZ (a side without contact points) never passes.
    assert_eq!(
        select_best(&[cand(0, 0.0, f64::INFINITY, 0.0)], 0.39, 1e300),
        Err(FailureReason::UnbalancedXoz)
    );
}
