//! XYZ text: one point per line, `x y z` separated by whitespace and/or
//! commas; `#` starts a comment that runs to the end of the line. Further
//! columns (colours, normals) are allowed and ignored. Points are metres in
//! the camera frame, pose unknown (`world_from_camera = None`).

use std::path::Path;

use super::error::CloudError;
use super::text::{malformed, next_line};
use super::{CloudFormat, PointSink, ReadReport, make_cloud, write_atomically};
use crate::cloud::{Cloud, CloudFrame};

/// Parses XYZ text held in `bytes`; `path` is only used in messages.
///
/// An empty file is an error; a file of only comments and blank lines is an
/// empty cloud.
pub fn parse_xyz(bytes: &[u8], path: &Path) -> Result<(Cloud, ReadReport), CloudError> {
    if bytes.is_empty() {
        return Err(malformed(path, "empty file"));
    }
    // A guess (a point line takes at least 6 bytes); the vector grows as needed.
    let mut sink = PointSink::with_capacity(bytes.len() / 24 + 1);
    let mut num_lines_with_points = 0;
    let mut pos = 0;
    let mut line_no = 0;
    while pos < bytes.len() {
        let (raw, next) = next_line(bytes, pos);
        line_no += 1;
        let offset = pos;
        pos = next;
        let line = std::str::from_utf8(raw).map_err(|_| {
            malformed(
                path,
                format!("line {line_no} (byte offset {offset}): not text"),
            )
        })?;
        let data = line.split('#').next().unwrap_or_default();
        let mut tokens = data
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty());
        let mut c = [0.0; 3];
        let mut n = 0;
        for slot in &mut c {
            let Some(t) = tokens.next() else { break };
            *slot = t.parse::<f64>().map_err(|_| {
                malformed(
                    path,
                    format!(
                        "line {line_no}: column {} {t:?} is not a number",
                        ["x", "y", "z"][n]
                    ),
                )
            })?;
            n += 1;
        }
        match n {
            0 => continue,
            3 => {
                sink.push(c[0], c[1], c[2]);
                num_lines_with_points += 1;
            }
            _ => {
                return Err(malformed(
                    path,
                    format!("line {line_no}: {n} values, expected at least 3 (x y z)"),
                ));
            }
        }
    }
    sink.points.shrink_to_fit();
    let report = ReadReport {
        num_points_in_file: num_lines_with_points,
        num_non_finite: sink.num_non_finite,
        organized: None,
        format: CloudFormat::Xyz,
    };
    Ok((make_cloud(sink.points, CloudFrame::Camera, None), report))
}

/// Writes `cloud` as XYZ text, `x y z` per line, each the shortest text that
/// parses back to the same `f64` (so XYZ round-trips every bit). XYZ carries no frame or pose: those
/// are lost. Written to a temporary file in the same folder, then renamed.
pub fn write_xyz(path: &Path, cloud: &Cloud) -> Result<(), CloudError> {
    use std::fmt::Write as _;
    let mut text = String::with_capacity(cloud.points.len() * 30);
    for p in &cloud.points {
        let _ = writeln!(text, "{} {} {}", p.x, p.y, p.z);
    }
    write_atomically(path, text.as_bytes())
}
