//! 3D files of a plan for a point-cloud viewer (MeshLab, CloudCompare, Open3D):
//! [`scene_ply`], the scene coloured by what step 1 made of it, and [`gripper_obj`],
//! the two fingers and the palm at the grasp pose and width. Both are in the plan's
//! world frame (the grasp's `frame`), metres, so they open on top of each other.
//!
//! The planner does no IO: these return the file contents; `pcagrasp plan --plot DIR`
//! writes them (`scene.ply`, `gripper.obj`) beside the SVG pictures of [`super::plot`].

use std::fmt::Write as _;

use super::grasp::Grasp;
use super::params::PlannerParams;
use super::trace::PlanOutcome;
use crate::cloud::Cloud;
use crate::geom::{Point3, Vector3};

/// Colour of the chosen object's points.
pub const OBJECT_RGB: [u8; 3] = [220, 30, 30];
/// Colour of the removed support plane's points.
pub const PLANE_RGB: [u8; 3] = [150, 150, 150];
/// Colour of points left after the table removal that belong to no cluster.
pub const UNCLUSTERED_RGB: [u8; 3] = [60, 60, 60];
/// Colours of the other clusters, in cluster order (cycled).
pub const CLUSTER_PALETTE: [[u8; 3]; 6] = [
    [31, 119, 180],
    [44, 160, 44],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

/// `scene.ply`: binary little-endian PLY, `x y z` as float and `red green blue` as uchar.
///
/// The points are those step 1 worked with: the voxel-grid points left after the table
/// removal (`FilterOutput::remaining`) coloured by cluster, the chosen object in red
/// ([`OBJECT_RGB`]), the other clusters from [`CLUSTER_PALETTE`], points of no cluster
/// dark grey; then, in grey ([`PLANE_RGB`]), the input points of the removed planes: the
/// points of `cloud` inside the range gate that lie less than the removal band above a
/// removed plane or anywhere below it (the band is `removal_margin_m` or 3 × the plane
/// fit's RMS, the larger, as in step 1). Without a step 1 (a plan of isolated points)
/// only the object's points are written, red.
pub fn scene_ply(outcome: &PlanOutcome, cloud: &Cloud, params: &PlannerParams) -> Vec<u8> {
    let mut points: Vec<([f32; 3], [u8; 3])> = Vec::new();
    let f32s = |p: &Point3| [p.x as f32, p.y as f32, p.z as f32];
    match &outcome.filter {
        Some(filter) => {
            let mut colour = vec![UNCLUSTERED_RGB; filter.remaining.len()];
            for (c, cluster) in filter.clusters.iter().enumerate() {
                let rgb = if Some(c) == filter.chosen_cluster {
                    OBJECT_RGB
                } else {
                    CLUSTER_PALETTE[c % CLUSTER_PALETTE.len()]
                };
                for &i in &cluster.indices {
                    if let Some(slot) = colour.get_mut(i) {
                        *slot = rgb;
                    }
                }
            }
            points.extend(filter.remaining.iter().map(f32s).zip(colour));
            if !filter.removed_planes.is_empty() {
                let camera = cloud.camera_in_world();
                let gate = &params.filter.distance;
                let world_from_camera = cloud.world_from_camera_or_identity();
                for p in &cloud.points {
                    let p_world = match cloud.frame {
                        crate::cloud::CloudFrame::World => *p,
                        crate::cloud::CloudFrame::Camera => world_from_camera * p,
                    };
                    let range = (p_world - camera).norm();
                    if !(range >= gate.min_range_m && range <= gate.max_range_m) {
                        continue;
                    }
                    let on_plane = filter.removed_planes.iter().any(|fit| {
                        let band = params.filter.plane.removal_margin_m.max(3.0 * fit.rms_m);
                        fit.plane.signed_distance(&p_world) <= band
                    });
                    if on_plane {
                        points.push((f32s(&p_world), PLANE_RGB));
                    }
                }
            }
        }
        None => {
            if let Some(frame) = outcome.trace.frame {
                points.extend(
                    outcome
                        .trace
                        .points_in_object
                        .iter()
                        .map(|p| (f32s(&frame.to_world(p)), OBJECT_RGB)),
                );
            }
        }
    }
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\ncomment pcagrasp plan: step 1 clusters, chosen \
         object red, removed plane grey; metres, world frame\nelement vertex {}\nproperty \
         float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar \
         green\nproperty uchar blue\nend_header\n",
        points.len()
    )
    .into_bytes();
    out.reserve(points.len() * 15);
    for (xyz, rgb) in points {
        for c in xyz {
            out.extend_from_slice(&c.to_le_bytes());
        }
        out.extend_from_slice(&rgb);
    }
    out
}

/// `gripper.obj`: the two fingers and the palm as boxes (groups `finger_left`,
/// `finger_right`, `palm`) at the grasp pose, the fingers' inner faces `width` apart.
/// `None` for a `no_grasp`.
///
/// Gripper axes: `approach` (the palm travels along it), `closing` (the fingers close
/// along it) and the pad axis `approach × closing` (the object frame's Y). The grasp
/// centre is the pad centre; the sizes are [`super::RobustParams`]' envelope (the one the
/// robust selection keeps off the table: finger thickness, tip ahead and base behind the
/// pad centre, palm depth and half-extents) and the pad height `finger_pad_height_m`.
pub fn gripper_obj(grasp: &Grasp, params: &PlannerParams) -> Option<String> {
    let (Some(position), Some(approach), Some(closing), Some(width)) =
        (grasp.position, grasp.approach, grasp.closing, grasp.width)
    else {
        return None;
    };
    let centre = Point3::from(Vector3::from(position));
    let a = Vector3::from(approach).normalize();
    let c = Vector3::from(closing);
    let c = (c - a * a.dot(&c)).normalize();
    let y = a.cross(&c);
    let r = &params.robust;
    let half_pad = 0.5 * params.finger_pad_height_m;
    let inner = 0.5 * width;
    let f = r.finger_thickness_m;
    // (name, closing, pad axis, approach) intervals relative to the grasp centre.
    let boxes = [
        (
            "finger_left",
            [-inner - f, -inner],
            [-half_pad, half_pad],
            [-r.finger_base_m, r.finger_tip_m],
        ),
        (
            "finger_right",
            [inner, inner + f],
            [-half_pad, half_pad],
            [-r.finger_base_m, r.finger_tip_m],
        ),
        (
            "palm",
            [-r.palm_half_width_m, r.palm_half_width_m],
            [-r.palm_half_height_m, r.palm_half_height_m],
            [-r.finger_base_m - r.palm_depth_m, -r.finger_base_m],
        ),
    ];
    let mut obj = String::from(
        "# pcagrasp plan: gripper fingers and palm at the grasp pose and width; metres, \
         world frame\n",
    );
    // Vertex k of a box: bit 0 → closing max, bit 1 → pad axis max, bit 2 → approach max.
    const FACES: [[usize; 4]; 6] = [
        [0, 2, 3, 1], // approach min
        [4, 5, 7, 6], // approach max
        [0, 1, 5, 4], // pad axis min
        [2, 6, 7, 3], // pad axis max
        [0, 4, 6, 2], // closing min
        [1, 3, 7, 5], // closing max
    ];
    for (b, (name, bc, by, ba)) in boxes.iter().enumerate() {
        let _ = writeln!(obj, "g {name}");
        for k in 0..8 {
            let p = centre + c * bc[k & 1] + y * by[(k >> 1) & 1] + a * ba[(k >> 2) & 1];
            let _ = writeln!(obj, "v {:.6} {:.6} {:.6}", p.x, p.y, p.z);
        }
        for face in FACES {
            let v: Vec<String> = face.iter().map(|i| (b * 8 + i + 1).to_string()).collect();
            let _ = writeln!(obj, "f {}", v.join(" "));
        }
    }
    Some(obj)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::synthetic::{bottle_profile, revolved_view, table_patch};
    use crate::geom::Isometry3;
    use crate::planner::plan;

    #[test]
    fn scene_and_gripper_files_of_a_bottle_on_a_table() {
        let camera = Point3::new(0.6, 0.1, 0.35);
        let mut points = revolved_view(&bottle_profile(), &camera, 0.003, 0.0005, 1);
        points.extend(table_patch(0.6, 0.004, 0.0005, 2));
        let world_from_camera =
            Isometry3::face_towards(&camera, &Point3::new(0.0, 0.0, 0.1), &-Vector3::z());
        let cloud = Cloud::in_world(points, world_from_camera);
        let params = PlannerParams::default();
        let out = plan(&cloud, &params).expect("valid input");
        let ply = scene_ply(&out, &cloud, &params);
        let end = b"end_header\n";
        let split = ply
            .windows(end.len())
            .position(|w| w == end)
            .expect("header")
            + end.len();
        let header = std::str::from_utf8(&ply[..split]).expect("ascii header");
        let n: usize = header
            .lines()
            .find_map(|l| l.strip_prefix("element vertex "))
            .expect("vertex count")
            .parse()
            .expect("number");
        assert_eq!(ply.len() - split, 15 * n, "15 bytes per vertex");
        let rgbs: Vec<[u8; 3]> = ply[split..]
            .chunks(15)
            .map(|v| [v[12], v[13], v[14]])
            .collect();
        let count = |rgb: [u8; 3]| rgbs.iter().filter(|c| **c == rgb).count();
        let filter = out.filter.as_ref().expect("step 1 ran");
        let object = filter.clusters[filter.chosen_cluster.expect("object")].len();
        assert_eq!(count(OBJECT_RGB), object);
        // The table patch is mostly plane: grey points, and none of them above the band.
        assert!(count(PLANE_RGB) > 1000, "{}", count(PLANE_RGB));
        for v in ply[split..].chunks(15) {
            if [v[12], v[13], v[14]] == PLANE_RGB {
                let z = f32::from_le_bytes([v[8], v[9], v[10], v[11]]);
                assert!(z < 0.01, "grey point at z = {z}");
            }
        }

        let obj = gripper_obj(&out.grasp, &params).expect("a grasp");
        let vertices: Vec<Point3> = obj
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split(' ').map(|x| x.parse().expect("number")).collect();
                Point3::new(c[0], c[1], c[2])
            })
            .collect();
        assert_eq!(vertices.len(), 24);
        assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 18);
        // The fingers' inner faces lie `width` apart along closing, about the grasp centre.
        let g = &out.grasp;
        let closing = Vector3::from(g.closing.expect("closing"));
        let centre = Vector3::from(g.position.expect("position"));
        let along = |p: &Point3| (p.coords - centre).dot(&closing);
        let left_max = vertices[..8].iter().map(along).fold(f64::MIN, f64::max);
        let right_min = vertices[8..16].iter().map(along).fold(f64::MAX, f64::min);
        assert!((right_min - left_max - g.width.expect("width")).abs() < 1e-5);
        // Every finger vertex is above the table (the robust selection checked).
        assert!(vertices.iter().all(|p| p.z > 0.0));
    }
}
