//! Stanford PLY: `ascii`, `binary_little_endian`, `binary_big_endian`.
//! Written by hand: see the module docs of [`super`] for why no PLY crate
//! is used. Only the `vertex` element's `x y z` are read; elements before it
//! are skipped (lists included), elements after it (faces) are ignored.

use std::path::Path;

use super::error::CloudError;
use super::text::{malformed, next_header_line, next_line, parse_f64, show_line, xyz_columns};
use super::{
    CloudFormat, Num, PlyEncoding, PointSink, ReadReport, Scalar, make_cloud, pose_from_viewpoint,
    viewpoint_of, write_atomically,
};
use crate::cloud::{Cloud, CloudFrame};
use crate::geom::Isometry3;

/// A property of an element.
#[derive(Debug, Clone)]
enum PropKind {
    Scalar(Num),
    /// `property list COUNT_TYPE ITEM_TYPE name`.
    List(Num, Num),
}

#[derive(Debug, Clone)]
struct Prop {
    name: String,
    kind: PropKind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Prop>,
}

#[derive(Debug)]
struct Header {
    encoding: PlyEncoding,
    elements: Vec<Element>,
    frame: CloudFrame,
    world_from_camera: Option<Isometry3>,
    data_start: usize,
    /// 1-based line number of `end_header`.
    end_line: usize,
}

const FRAME_WORLD_COMMENT: &str = "pcagrasp frame world";
const VIEWPOINT_COMMENT: &str = "pcagrasp viewpoint";

fn num_of(ty: &str) -> Option<Num> {
    Some(match ty {
        "char" | "int8" => Num::I8,
        "uchar" | "uint8" => Num::U8,
        "short" | "int16" => Num::I16,
        "ushort" | "uint16" => Num::U16,
        "int" | "int32" => Num::I32,
        "uint" | "uint32" => Num::U32,
        "float" | "float32" => Num::F32,
        "double" | "float64" => Num::F64,
        _ => return None,
    })
}

/// Parses a PLY file held in `bytes`; `path` is only used in messages.
///
/// Returns the finite vertices (metres, camera frame unless the header has
/// `comment pcagrasp frame world`), with `world_from_camera` from a
/// `comment pcagrasp viewpoint tx ty tz qw qx qy qz` line (else `None`).
pub fn parse_ply(bytes: &[u8], path: &Path) -> Result<(Cloud, ReadReport), CloudError> {
    if bytes.is_empty() {
        return Err(malformed(path, "empty file"));
    }
    let header = parse_header(bytes).map_err(|m| malformed(path, m))?;
    let (sink, count) = match header.encoding {
        PlyEncoding::Ascii => read_ascii(bytes, &header),
        PlyEncoding::BinaryLittleEndian => read_binary(bytes, &header, false),
        PlyEncoding::BinaryBigEndian => read_binary(bytes, &header, true),
    }
    .map_err(|m| malformed(path, m))?;
    let report = ReadReport {
        num_points_in_file: count,
        num_non_finite: sink.num_non_finite,
        organized: None,
        format: CloudFormat::Ply(header.encoding),
    };
    Ok((
        make_cloud(sink.points, header.frame, header.world_from_camera),
        report,
    ))
}

fn parse_header(bytes: &[u8]) -> Result<Header, String> {
    let (first, mut pos) = next_line(bytes, 0);
    if first.trim_ascii() != b"ply" {
        return Err(format!(
            "not a PLY file: first line is {:?}, expected \"ply\"",
            show_line(first)
        ));
    }
    let mut line_no = 1;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut frame = CloudFrame::Camera;
    let mut world_from_camera = None;
    loop {
        let line = next_header_line(bytes, &mut pos, &mut line_no, "end_header", "")?;
        let mut tokens = line.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let values: Vec<&str> = tokens.collect();
        match keyword {
            "format" => {
                if encoding.is_some() {
                    return Err(format!("line {line_no}: format given twice"));
                }
                encoding = Some(match values.first().copied() {
                    Some("ascii") => PlyEncoding::Ascii,
                    Some("binary_little_endian") => PlyEncoding::BinaryLittleEndian,
                    Some("binary_big_endian") => PlyEncoding::BinaryBigEndian,
                    _ => {
                        return Err(format!(
                            "line {line_no}: unknown format {:?} (expected ascii, binary_little_endian or binary_big_endian)",
                            values.join(" ")
                        ));
                    }
                });
            }
            "comment" => {
                let text = line["comment".len()..].trim();
                if text == FRAME_WORLD_COMMENT {
                    frame = CloudFrame::World;
                } else if let Some(rest) = text.strip_prefix(VIEWPOINT_COMMENT) {
                    let vals: Vec<&str> = rest.split_ascii_whitespace().collect();
                    if vals.len() != 7 {
                        return Err(format!(
                            "line {line_no}: {VIEWPOINT_COMMENT} needs 7 values (tx ty tz qw qx qy qz), found {}",
                            vals.len()
                        ));
                    }
                    let mut v = [0.0; 7];
                    for (slot, token) in v.iter_mut().zip(&vals) {
                        *slot =
                            parse_f64(token, || format!("line {line_no}: {VIEWPOINT_COMMENT}"))?;
                    }
                    world_from_camera =
                        Some(pose_from_viewpoint(v).map_err(|m| format!("line {line_no}: {m}"))?);
                }
            }
            "obj_info" => {}
            "element" => {
                let [name, count] = values.as_slice() else {
                    return Err(format!("line {line_no}: element needs a name and a count"));
                };
                let count = count.parse::<usize>().map_err(|_| {
                    format!("line {line_no}: element {name:?} count {count:?} is not a non-negative integer")
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            "property" => {
                let Some(element) = elements.last_mut() else {
                    return Err(format!("line {line_no}: property before any element"));
                };
                let unknown = |ty: &str| {
                    format!(
                        "line {line_no}: unknown property type {ty:?} in element {:?}",
                        element.name
                    )
                };
                let prop = match values.as_slice() {
                    ["list", count_ty, item_ty, name] => Prop {
                        name: name.to_string(),
                        kind: PropKind::List(
                            num_of(count_ty).ok_or_else(|| unknown(count_ty))?,
                            num_of(item_ty).ok_or_else(|| unknown(item_ty))?,
                        ),
                    },
                    [ty, name] if *ty != "list" => Prop {
                        name: name.to_string(),
                        kind: PropKind::Scalar(num_of(ty).ok_or_else(|| unknown(ty))?),
                    },
                    _ => {
                        return Err(format!(
                            "line {line_no}: malformed property line {:?}",
                            show_line(line.as_bytes())
                        ));
                    }
                };
                element.props.push(prop);
            }
            "end_header" => break,
            _ => {
                return Err(format!(
                    "line {line_no}: unknown header keyword {:?}",
                    show_line(keyword.as_bytes())
                ));
            }
        }
    }
    Ok(Header {
        encoding: encoding.ok_or("header has no format line")?,
        elements,
        frame,
        world_from_camera,
        data_start: pos,
        end_line: line_no,
    })
}

/// The vertex element's index and the indices of x, y, z among its properties.
fn vertex_layout(h: &Header) -> Result<(usize, [usize; 3]), String> {
    let vi = h
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or("no vertex element in the header")?;
    let v = &h.elements[vi];
    if let Some(p) = v
        .props
        .iter()
        .find(|p| matches!(p.kind, PropKind::List(..)))
    {
        return Err(format!(
            "list property {:?} in the vertex element is not supported",
            p.name
        ));
    }
    let mut xyz = [0; 3];
    for (slot, axis) in xyz.iter_mut().zip(["x", "y", "z"]) {
        *slot = v
            .props
            .iter()
            .position(|p| p.name == axis)
            .ok_or_else(|| format!("vertex element has no property {axis:?}"))?;
    }
    Ok((vi, xyz))
}

fn scalar(p: &Prop) -> Num {
    match p.kind {
        PropKind::Scalar(n) => n,
        // vertex_layout rejected list properties in the vertex element.
        PropKind::List(_, item) => item,
    }
}

fn read_binary(bytes: &[u8], h: &Header, be: bool) -> Result<(PointSink, usize), String> {
    let (vi, xyz) = vertex_layout(h)?;
    let mut pos = h.data_start;
    let truncated = |what: &str, pos: usize| {
        format!(
            "truncated body: {what} runs past the end of the file at byte offset {pos} (file is {} bytes)",
            bytes.len()
        )
    };
    // Skip the elements before the vertices.
    for e in &h.elements[..vi] {
        if e.props
            .iter()
            .all(|p| matches!(p.kind, PropKind::Scalar(_)))
        {
            let stride: usize = e.props.iter().map(|p| scalar(p).size()).sum();
            let skip = e
                .count
                .checked_mul(stride)
                .filter(|&s| s <= bytes.len() - pos)
                .ok_or_else(|| truncated(&format!("element {:?}", e.name), pos))?;
            pos += skip;
            continue;
        }
        // Each item consumes at least one byte, so this loop is bounded by
        // the file's length, whatever the declared count.
        for item in 0..e.count {
            for p in &e.props {
                let what = || format!("element {:?} item {item} property {:?}", e.name, p.name);
                match p.kind {
                    PropKind::Scalar(n) => {
                        if bytes.len() - pos < n.size() {
                            return Err(truncated(&what(), pos));
                        }
                        pos += n.size();
                    }
                    PropKind::List(cn, item_n) => {
                        if bytes.len() - pos < cn.size() {
                            return Err(truncated(&what(), pos));
                        }
                        let len = cn.read(&bytes[pos..], be);
                        if !(len >= 0.0 && len.fract() == 0.0) {
                            return Err(format!(
                                "{}: list length {len} at byte offset {pos} is not a count",
                                what()
                            ));
                        }
                        pos += cn.size();
                        let skip = (len as usize)
                            .checked_mul(item_n.size())
                            .filter(|&s| s <= bytes.len() - pos)
                            .ok_or_else(|| truncated(&what(), pos))?;
                        pos += skip;
                    }
                }
            }
        }
    }
    let v = &h.elements[vi];
    let stride: usize = v.props.iter().map(|p| scalar(p).size()).sum();
    let offsets = xyz.map(|i| v.props[..i].iter().map(|p| scalar(p).size()).sum::<usize>());
    let nums = xyz.map(|i| scalar(&v.props[i]));
    let need = v.count.checked_mul(stride);
    let body = &bytes[pos..];
    match need {
        Some(need) if need <= body.len() => {
            let mut sink = PointSink::with_capacity(v.count);
            if stride > 0 {
                for rec in body[..need].chunks_exact(stride) {
                    sink.push(
                        nums[0].read(&rec[offsets[0]..], be),
                        nums[1].read(&rec[offsets[1]..], be),
                        nums[2].read(&rec[offsets[2]..], be),
                    );
                }
            }
            Ok((sink, v.count))
        }
        _ => Err(format!(
            "truncated body: {} vertices × {stride} bytes expected after byte offset {pos}, found {} bytes",
            v.count,
            body.len()
        )),
    }
}

fn read_ascii(bytes: &[u8], h: &Header) -> Result<(PointSink, usize), String> {
    let (vi, xyz) = vertex_layout(h)?;
    let mut pos = h.data_start;
    let mut line_no = h.end_line;
    // The next non-empty data line, or None at the end of the file.
    let next_data_line = |pos: &mut usize, line_no: &mut usize| -> Option<(&[u8], usize)> {
        while *pos < bytes.len() {
            let (raw, next) = next_line(bytes, *pos);
            *pos = next;
            *line_no += 1;
            if !raw.trim_ascii().is_empty() {
                return Some((raw, *line_no));
            }
        }
        None
    };
    for e in &h.elements[..vi] {
        for item in 0..e.count {
            if next_data_line(&mut pos, &mut line_no).is_none() {
                return Err(format!(
                    "truncated body: element {:?} declares {} items but the file ends after {item}",
                    e.name, e.count
                ));
            }
        }
    }
    let v = &h.elements[vi];
    let nprops = v.props.len();
    let nums = xyz.map(|i| scalar(&v.props[i]));
    let remaining = bytes.len() - pos;
    let mut sink = PointSink::with_capacity(v.count.min(remaining / (2 * nprops) + 1));
    for item in 0..v.count {
        let Some((raw, ln)) = next_data_line(&mut pos, &mut line_no) else {
            return Err(format!(
                "truncated body: {} vertices declared but the file ends after {item}",
                v.count
            ));
        };
        let line =
            std::str::from_utf8(raw).map_err(|_| format!("line {ln}: data line is not text"))?;
        let (tok, n) = xyz_columns(line, xyz);
        if n != nprops {
            return Err(format!(
                "line {ln}: vertex {item} has {n} values, expected {nprops}"
            ));
        }
        let mut c = [0.0; 3];
        for a in 0..3 {
            c[a] = nums[a].parse(tok[a]).ok_or_else(|| {
                format!(
                    "line {ln}: vertex {item} property {:?}: {:?} is not a number",
                    ["x", "y", "z"][a],
                    tok[a]
                )
            })?;
        }
        sink.push(c[0], c[1], c[2]);
    }
    Ok((sink, v.count))
}

/// Writes `cloud` as PLY with `float` coordinates: see [`write_ply_with`].
pub fn write_ply(path: &Path, cloud: &Cloud, encoding: PlyEncoding) -> Result<(), CloudError> {
    write_ply_with(path, cloud, encoding, Scalar::F32)
}

/// Writes `cloud` as PLY: one `vertex` element with `x y z` of type `scalar`,
/// `comment pcagrasp frame world` for a world-frame cloud, and
/// `comment pcagrasp viewpoint tx ty tz qw qx qy qz` when `world_from_camera`
/// is known. Written to a temporary file in the same folder, then renamed.
pub fn write_ply_with(
    path: &Path,
    cloud: &Cloud,
    encoding: PlyEncoding,
    scalar: Scalar,
) -> Result<(), CloudError> {
    write_atomically(path, &encode_ply(cloud, encoding, scalar))
}

/// The bytes of a PLY file (see [`write_ply_with`]).
pub(crate) fn encode_ply(cloud: &Cloud, encoding: PlyEncoding, scalar: Scalar) -> Vec<u8> {
    use std::fmt::Write as _;
    let n = cloud.points.len();
    let format = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    let ty = match scalar {
        Scalar::F32 => "float",
        Scalar::F64 => "double",
    };
    let mut head = format!("ply\nformat {format} 1.0\ncomment written by pcagrasp\n");
    if cloud.frame == CloudFrame::World {
        let _ = writeln!(head, "comment {FRAME_WORLD_COMMENT}");
    }
    if let Some(pose) = &cloud.world_from_camera {
        let v = viewpoint_of(pose);
        let _ = writeln!(
            head,
            "comment {VIEWPOINT_COMMENT} {} {} {} {} {} {} {}",
            v[0], v[1], v[2], v[3], v[4], v[5], v[6]
        );
    }
    let _ = write!(
        head,
        "element vertex {n}\nproperty {ty} x\nproperty {ty} y\nproperty {ty} z\nend_header\n"
    );
    let mut out = head.into_bytes();
    let be = encoding == PlyEncoding::BinaryBigEndian;
    match encoding {
        PlyEncoding::Ascii => {
            let mut line = String::new();
            for p in &cloud.points {
                line.clear();
                let _ = match scalar {
                    Scalar::F32 => writeln!(line, "{} {} {}", p.x as f32, p.y as f32, p.z as f32),
                    Scalar::F64 => writeln!(line, "{} {} {}", p.x, p.y, p.z),
                };
                out.extend_from_slice(line.as_bytes());
            }
        }
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
            for p in &cloud.points {
                for c in [p.x, p.y, p.z] {
                    match (scalar, be) {
                        (Scalar::F32, false) => out.extend_from_slice(&(c as f32).to_le_bytes()),
                        (Scalar::F32, true) => out.extend_from_slice(&(c as f32).to_be_bytes()),
                        (Scalar::F64, false) => out.extend_from_slice(&c.to_le_bytes()),
                        (Scalar::F64, true) => out.extend_from_slice(&c.to_be_bytes()),
                    }
                }
            }
        }
    }
    out
}
