//! Unit tests of [`super`] (`viewpoint_change`).

use super::*;
use crate::planner::grasp::PlaneJson;
use crate::planner::plan_object;
use std::f64::consts::FRAC_PI_2;

#[test]
fn eq_6_is_the_axis_angle_rotation() {
    for (axis, angle) in [
        (Vector3::z(), 0.3),
        (Vector3::new(0.2, -0.5, 0.8), 1.1),
        (Vector3::new(-1.0, 0.1, 0.0), -2.5),
    ] {
        let m = rotation_matrix(&axis, angle);
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        assert!((m - r.matrix()).norm() < 1e-12, "{m} vs {r}");
    }
    // About +Z by 90°: x → y.
    let p = rotate_about_axis(
        &Point3::new(1.0, 0.0, 0.5),
        &Point3::origin(),
        &Vector3::z(),
        FRAC_PI_2,
    );
    assert!((p - Point3::new(0.0, 1.0, 0.5)).norm() < 1e-12);
}

#[test]
fn alpha_is_the_angle_between_view_and_plane() {
    // Facing the plane head-on (its trace along X): α = π/2; edge-on (along Z): α = 0.
    assert!((alpha_of_tangent([1.0, 0.0]) - FRAC_PI_2).abs() < 1e-15);
    assert!(alpha_of_tangent([0.0, 1.0]).abs() < 1e-15);
    let (s, c) = 30f64.to_radians().sin_cos();
    // Trace 30° from X: the view (+Z) is 60° from it, whichever way the trace points.
    for t in [[c, s], [-c, s], [c, -s], [-c, -s]] {
        assert!((alpha_of_tangent(t) - 60f64.to_radians()).abs() < 1e-12);
    }
}

/// After the move the view direction (sin β, cos β) is along the normal (normal move) or
/// along the trace (tangent move), for every orientation of the plane.
#[test]
fn beta_turns_the_view_onto_the_target() {
    for k in 0..72 {
        let theta = (k as f64 + 0.37) * 5f64.to_radians();
        let t = [theta.cos(), theta.sin()];
        let alpha = alpha_of_tangent(t);
        for (mv, target) in [(ViewMove::Normal, [-t[1], t[0]]), (ViewMove::Tangent, t)] {
            let beta = signed_beta(alpha, mv, t);
            let expect = if mv == ViewMove::Normal {
                FRAC_PI_2 - alpha
            } else {
                alpha
            };
            assert!((beta.abs() - expect).abs() < 1e-12);
            let view = [beta.sin(), beta.cos()];
            let cross = view[0] * target[1] - view[1] * target[0];
            assert!(
                cross.abs() < 1e-9,
                "θ {theta}, {mv:?}: β {beta}, cross {cross}"
            );
        }
    }
}

/// Points on the faces of an upright box (size sx × sy × sz, yawed by `yaw` about world
/// +Z, standing at the origin) that a camera at `eye` sees: a grid on each face whose
/// outward normal points to the camera (occlusion by the box itself is exactly that).
fn box_view(size: [f64; 3], yaw: f64, eye: &Point3, spacing: f64) -> Vec<Point3> {
    let rot = rotation_matrix(&Vector3::z(), yaw);
    let half = [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0];
    let mut out = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut n = Vector3::zeros();
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let centre_local = n * half[axis] + Vector3::new(0.0, 0.0, half[2]);
            let normal_world = rot * n;
            let centre_world = rot * centre_local;
            if normal_world.dot(&(eye.coords - centre_world)) <= 0.0 {
                continue;
            }
            let (nu, nv) = ((size[u] / spacing) as i64, (size[v] / spacing) as i64);
            for i in 0..=nu {
                for j in 0..=nv {
                    let mut p = centre_local;
                    p[u] += -half[u] + size[u] * i as f64 / nu as f64;
                    p[v] += -half[v] + size[v] * j as f64 / nv as f64;
                    out.push(Point3::from(rot * p));
                }
            }
        }
    }
    out
}

/// The oatmeal box of Fig. 13 (6.5 × 14 × 19 cm) seen nearly face-on on its 14 cm side:
/// too wide for the 85 mm gripper; the main plane is that face (W_m ≈ 14 cm ≥ G_r), so
/// the camera moves along its tangent by β = α, and the second view plans across the
/// 6.5 cm side.
#[test]
fn oatmeal_box_too_wide_then_grasped_after_the_tangent_move() {
    let size = [0.065, 0.14, 0.19];
    let eye = Point3::new(0.5, 0.12, 0.15); // 13.5° off the 14 cm face's normal (+X), below the top
    let params = PlannerParams::default();
    let first = plan_object(
        &box_view(size, 0.0, &eye, 0.004),
        &eye,
        &Vector3::z(),
        &params,
    )
    .expect("valid input");
    assert_eq!(first.grasp.failure, Some(FailureReason::TooWide));
    let change = next_viewpoint(&first, &params).expect("a move");
    let plane = change.main_plane;
    assert!(
        plane.normal_in_world.dot(&Vector3::x()) > 0.999,
        "{plane:?}"
    );
    assert!((plane.width_m - 0.14).abs() < 0.01, "W_m {}", plane.width_m);
    assert_eq!(change.view_move, ViewMove::Tangent);
    // The move follows the planner's viewpoint tuning: no rotation under π/2 is worth it.
    let mut strict = params.clone();
    strict.viewpoint.min_rotation_rad = FRAC_PI_2;
    assert_eq!(
        next_viewpoint(&first, &strict),
        Err(NoNextView::AlreadyThere)
    );
    // α: the view direction (eye to centroid, horizontal here) against the face (its
    // trace along world Y); about 77° (13° off the face's normal).
    let view = change.centroid_in_world - eye;
    let expect = view.x.abs().atan2(view.y.abs());
    assert!(
        (change.alpha_rad - expect).abs() < 0.01,
        "α {} vs {expect}",
        change.alpha_rad
    );
    assert!((change.beta_rad.abs() - change.alpha_rad).abs() < 1e-12);
    // Same distance to the axis and height along it.
    let axis = change.axis_in_world;
    let c = change.centroid_in_world;
    let (old, new) = (eye - c, change.new_camera_in_world - c);
    assert!((old.dot(&axis) - new.dot(&axis)).abs() < 1e-9);
    assert!(
        ((old - axis * old.dot(&axis)).norm() - (new - axis * new.dot(&axis)).norm()).abs() < 1e-9
    );
    // The new view looks along the 14 cm face (world ±Y): it sees the 6.5 cm face.
    let eye2 = change.new_camera_in_world;
    let horizontal = Vector3::new(eye2.x - c.x, eye2.y - c.y, 0.0).normalize();
    assert!(horizontal.y.abs() > 0.99, "{horizontal}");
    let second = plan_object(
        &box_view(size, 0.0, &eye2, 0.004),
        &eye2,
        &Vector3::z(),
        &params,
    )
    .expect("valid input");
    assert_eq!(
        second.grasp.status,
        GraspStatus::Ok,
        "{:?}",
        second.grasp.failure
    );
    let w = second.grasp.width.expect("ok grasp");
    assert!((w - 0.065).abs() < 0.006, "width {w}");
    assert_eq!(next_viewpoint(&second, &params), Err(NoNextView::Planned));
}

/// A face narrower than the gripper (8 cm) dominating an oblique view of a 7 × 8 × 19 cm
/// box, 40° off its normal: the view is too wide (8·cos 40° + 7·sin 40° = 10.6 cm), the
/// main plane is that face (W_m ≈ 8 cm < G_r), so the camera turns toward its normal by
/// β = π/2 − α = 40°, and from there the grasp closes across it.
#[test]
fn narrow_dominant_face_gives_the_normal_move() {
    let size = [0.08, 0.07, 0.19];
    let off = 40f64.to_radians();
    let eye = Point3::new(0.6 * off.sin(), 0.6 * off.cos(), 0.15); // below the top face
    let params = PlannerParams::default();
    let first = plan_object(
        &box_view(size, 0.0, &eye, 0.004),
        &eye,
        &Vector3::z(),
        &params,
    )
    .expect("valid input");
    assert_eq!(first.grasp.failure, Some(FailureReason::TooWide));
    let change = next_viewpoint(&first, &params).expect("a move");
    assert_eq!(change.view_move, ViewMove::Normal);
    assert!(change.main_plane.normal_in_world.dot(&Vector3::y()) > 0.999);
    assert!((change.main_plane.width_m - 0.08).abs() < 0.006);
    // α against the face's trace along world X: about 50°.
    let view = change.centroid_in_world - eye;
    let expect = view.y.abs().atan2(view.x.abs());
    assert!(
        (change.alpha_rad - expect).abs() < 0.01,
        "α {} vs {expect}",
        change.alpha_rad
    );
    assert!((change.beta_rad.abs() - (FRAC_PI_2 - change.alpha_rad)).abs() < 1e-12);
    let eye2 = change.new_camera_in_world;
    let c = change.centroid_in_world;
    let horizontal = Vector3::new(eye2.x - c.x, eye2.y - c.y, 0.0).normalize();
    assert!(horizontal.y > 0.999, "faces the +Y face: {horizontal}");
    let second = plan_object(
        &box_view(size, 0.0, &eye2, 0.004),
        &eye2,
        &Vector3::z(),
        &params,
    )
    .expect("valid input");
    assert_eq!(
        second.grasp.status,
        GraspStatus::Ok,
        "{:?}",
        second.grasp.failure
    );
    assert!((second.grasp.width.expect("ok") - 0.08).abs() < 0.005);
}

#[test]
fn no_move_without_a_frame_or_after_a_grasp() {
    let params = PlannerParams::default();
    let eye = Point3::new(0.6, 0.0, 0.3);
    let empty = plan_object(&[], &eye, &Vector3::z(), &params).expect("valid input");
    assert_eq!(
        next_viewpoint(&empty, &params),
        Err(NoNextView::NoObjectFrame)
    );
}

/// When the rule's rotation β would put the sensor under the support plane, the move goes
/// the other way round to the same line (β − π·sign β); when both are under it, no move.
/// The box view of [`narrow_dominant_face_gives_the_normal_move`], with a support plane
/// through the centroid whose normal points at the camera the β rotation would avoid.
#[test]
fn under_the_table_turns_the_other_way_round() {
    let size = [0.08, 0.07, 0.19];
    let off = 40f64.to_radians();
    let eye = Point3::new(0.6 * off.sin(), 0.6 * off.cos(), 0.15);
    let params = PlannerParams::default();
    let mut first = plan_object(
        &box_view(size, 0.0, &eye, 0.004),
        &eye,
        &Vector3::z(),
        &params,
    )
    .expect("valid input");
    let rule = next_viewpoint(&first, &params).expect("a move");
    assert!(!rule.other_way_round);
    let c = rule.centroid_in_world;
    // A plane through the centroid with the rule's new camera on its lower side.
    let away = c - rule.new_camera_in_world;
    let normal = Vector3::new(away.x, away.y, 0.0).normalize();
    first.grasp.support_plane = Some(PlaneJson {
        normal: normal.into(),
        offset: -normal.dot(&c.coords),
    });
    let turned = next_viewpoint(&first, &params).expect("the other way round");
    assert!(turned.other_way_round);
    let want = rule.beta_rad - std::f64::consts::PI.copysign(rule.beta_rad);
    assert!((turned.beta_rad - want).abs() < 1e-12);
    // The same line through the axis, from the other side.
    let (a, b) = (rule.new_camera_in_world - c, turned.new_camera_in_world - c);
    let (a, b) = (Vector3::new(a.x, a.y, 0.0), Vector3::new(b.x, b.y, 0.0));
    assert!((a.normalize() + b.normalize()).norm() < 1e-9);
    assert!((turned.new_camera_in_world.z - rule.new_camera_in_world.z).abs() < 1e-3);
    // A plane both cameras lie under (its normal along the axis, above the cameras).
    first.grasp.support_plane = Some(PlaneJson {
        normal: [0.0, 0.0, 1.0],
        offset: -1.0,
    });
    assert_eq!(
        next_viewpoint(&first, &params),
        Err(NoNextView::BelowSupport)
    );
}

#[test]
fn params_are_set_by_key_and_checked() {
    let mut p = ViewpointParams::default();
    p.set("min_rotation_deg", "10").expect("valid");
    assert!((p.min_rotation_rad - 10f64.to_radians()).abs() < 1e-15);
    p.set("max_hypothesis_points", "12").expect("valid");
    assert_eq!(p.max_hypothesis_points, 12);
    p.set("min_height_above_support_m", "0.1").expect("valid");
    assert_eq!(p.min_height_above_support_m, 0.1);
    let before = p.clone();
    for (key, value, field) in [
        ("plane_tolerance_m", "-1", "plane_tolerance_m"),
        ("plane_tolerance_m", "abc", "plane_tolerance_m"),
        ("max_hypothesis_points", "1", "max_hypothesis_points"),
        ("min_rotation_deg", "100", "min_rotation_deg"),
        (
            "min_height_above_support_m",
            "NaN",
            "min_height_above_support_m",
        ),
        ("min_rotation", "5", "viewpoint"),
    ] {
        match p.set(key, value) {
            Err(PlanError::InvalidParams { field: f, .. }) => assert_eq!(f, field, "{key}={value}"),
            other => panic!("{key}={value}: {other:?}"),
        }
        assert_eq!(p, before, "unchanged on error");
    }
}

#[test]
fn the_planner_params_carry_the_viewpoint_change_s_tuning() {
    let mut params = PlannerParams::default();
    params
        .set("viewpoint.min_rotation_deg", "10")
        .expect("a viewpoint key");
    assert!((params.viewpoint.min_rotation_rad - 10f64.to_radians()).abs() < 1e-15);
    match params.set("viewpoint.min_rotation_deg", "100") {
        Err(PlanError::InvalidParam { key, .. }) => assert_eq!(key, "viewpoint.min_rotation_deg"),
        other => panic!("{other:?}"),
    }
    // A TOML table is checked as a whole by `validate`, naming the field.
    let from_toml: PlannerParams =
        toml::from_str("[viewpoint]\nmax_hypothesis_points = 1\n").expect("parses");
    match from_toml.validate() {
        Err(PlanError::InvalidParams { field, .. }) => {
            assert_eq!(field, "viewpoint.max_hypothesis_points")
        }
        other => panic!("{other:?}"),
    }
}
