//! PCL's PCD format, v0.5–0.7: `ascii`, `binary` and `binary_compressed`
//! (LZF, via the `lzf` crate). Written by hand: see the module docs of
//! [`super`] for why no PCD crate is used.

use std::path::Path;

use super::error::CloudError;
use super::text::{malformed, next_header_line, next_line, parse_f64, show_line, xyz_columns};
use super::{
    CloudFormat, Num, PcdEncoding, PointSink, ReadReport, is_identity, make_cloud,
    pose_from_viewpoint,
};
use crate::cloud::{Cloud, CloudFrame};

pub(super) mod write;

pub use write::{write_pcd, write_pcd_with};

/// One `FIELDS` entry with its `SIZE`, `TYPE` and `COUNT`.
#[derive(Debug, Clone)]
struct Field {
    name: String,
    num: Num,
    count: usize,
}

impl Field {
    /// Bytes per point.
    fn bytes(&self) -> usize {
        self.num.size() * self.count
    }
}

/// A validated PCD header.
#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    /// Indices into `fields` of x, y, z.
    xyz: [usize; 3],
    width: usize,
    height: usize,
    points: usize,
    viewpoint: [f64; 7],
    encoding: PcdEncoding,
    frame: CloudFrame,
    /// Byte offset where the body starts (just past the `DATA` line).
    data_start: usize,
    /// 1-based line number of the `DATA` line.
    data_line: usize,
}

impl Header {
    /// Bytes per point (sum of SIZE × COUNT); checked not to overflow.
    fn point_size(&self) -> usize {
        self.fields.iter().map(Field::bytes).sum()
    }
}

/// The comment our writers put in the header of a world-frame cloud.
const FRAME_WORLD_COMMENT: &str = "pcagrasp frame world";

/// Parses a PCD file held in `bytes`; `path` is only used in messages.
///
/// Returns the finite points (metres, in the frame the file says: the camera
/// frame unless the header has `# pcagrasp frame world`), with
/// `world_from_camera` from `VIEWPOINT` (`None` for the identity on a
/// camera-frame cloud: PCL's default, "pose unknown").
pub fn parse_pcd(bytes: &[u8], path: &Path) -> Result<(Cloud, ReadReport), CloudError> {
    if bytes.is_empty() {
        return Err(malformed(path, "empty file"));
    }
    let header = parse_header(bytes).map_err(|m| malformed(path, m))?;
    let sink = match header.encoding {
        PcdEncoding::Ascii => read_ascii(bytes, &header),
        PcdEncoding::Binary => read_binary(bytes, &header),
        PcdEncoding::BinaryCompressed => read_compressed(bytes, &header),
    }
    .map_err(|m| malformed(path, m))?;
    let pose = pose_from_viewpoint(header.viewpoint)
        .map_err(|m| malformed(path, format!("VIEWPOINT: {m}")))?;
    let world_from_camera = match header.frame {
        CloudFrame::World => Some(pose),
        CloudFrame::Camera if is_identity(&pose) => None,
        CloudFrame::Camera => Some(pose),
    };
    let report = ReadReport {
        num_points_in_file: header.points,
        num_non_finite: sink.num_non_finite,
        organized: (header.height > 1).then_some((header.width, header.height)),
        format: CloudFormat::Pcd(header.encoding),
    };
    Ok((
        make_cloud(sink.points, header.frame, world_from_camera),
        report,
    ))
}

fn parse_usize(token: &str, what: &str, line: usize) -> Result<usize, String> {
    token
        .parse::<usize>()
        .map_err(|_| format!("line {line}: {what} {token:?} is not a non-negative integer"))
}

fn parse_header(bytes: &[u8]) -> Result<Header, String> {
    let mut fields: Option<Vec<String>> = None;
    let mut sizes: Option<Vec<usize>> = None;
    let mut types: Option<Vec<String>> = None;
    let mut counts: Option<Vec<usize>> = None;
    let mut width: Option<usize> = None;
    let mut height: Option<usize> = None;
    let mut points: Option<usize> = None;
    let mut viewpoint: Option<[f64; 7]> = None;
    let mut frame = CloudFrame::Camera;
    let mut pos = 0;
    let mut line_no = 0;
    let (encoding, data_start) = loop {
        let line = next_header_line(
            bytes,
            &mut pos,
            &mut line_no,
            "a DATA line",
            " (is the DATA line missing?)",
        )?;
        if line.is_empty() {
            continue;
        }
        if let Some(comment) = line.strip_prefix('#') {
            if comment.trim() == FRAME_WORLD_COMMENT {
                frame = CloudFrame::World;
            }
            continue;
        }
        let mut tokens = line.split_ascii_whitespace();
        let keyword = tokens.next().unwrap_or_default().to_ascii_uppercase();
        let values: Vec<&str> = tokens.collect();
        let once = |seen: bool| {
            if seen {
                Err(format!("line {line_no}: {keyword} given twice"))
            } else {
                Ok(())
            }
        };
        let single = |what: &str| -> Result<usize, String> {
            match values.as_slice() {
                [v] => parse_usize(v, what, line_no),
                _ => Err(format!(
                    "line {line_no}: {what} needs one value, found {}",
                    values.len()
                )),
            }
        };
        match keyword.as_str() {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => {
                once(fields.is_some())?;
                fields = Some(values.iter().map(|s| s.to_string()).collect());
            }
            "SIZE" => {
                once(sizes.is_some())?;
                sizes = Some(
                    values
                        .iter()
                        .map(|v| parse_usize(v, "SIZE", line_no))
                        .collect::<Result<_, _>>()?,
                );
            }
            "TYPE" => {
                once(types.is_some())?;
                types = Some(values.iter().map(|s| s.to_string()).collect());
            }
            "COUNT" => {
                once(counts.is_some())?;
                counts = Some(
                    values
                        .iter()
                        .map(|v| parse_usize(v, "COUNT", line_no))
                        .collect::<Result<_, _>>()?,
                );
            }
            "WIDTH" => {
                once(width.is_some())?;
                width = Some(single("WIDTH")?);
            }
            "HEIGHT" => {
                once(height.is_some())?;
                height = Some(single("HEIGHT")?);
            }
            "POINTS" => {
                once(points.is_some())?;
                points = Some(single("POINTS")?);
            }
            "VIEWPOINT" => {
                once(viewpoint.is_some())?;
                if values.len() != 7 {
                    return Err(format!(
                        "line {line_no}: VIEWPOINT needs 7 values (tx ty tz qw qx qy qz), found {}",
                        values.len()
                    ));
                }
                let mut v = [0.0; 7];
                for (slot, token) in v.iter_mut().zip(&values) {
                    *slot = parse_f64(token, || format!("line {line_no}: VIEWPOINT"))?;
                }
                viewpoint = Some(v);
            }
            "DATA" => {
                let encoding = match values.as_slice() {
                    [v] if v.eq_ignore_ascii_case("ascii") => PcdEncoding::Ascii,
                    [v] if v.eq_ignore_ascii_case("binary") => PcdEncoding::Binary,
                    [v] if v.eq_ignore_ascii_case("binary_compressed") => {
                        PcdEncoding::BinaryCompressed
                    }
                    _ => {
                        return Err(format!(
                            "line {line_no}: unknown DATA {:?} (expected ascii, binary or binary_compressed)",
                            values.join(" ")
                        ));
                    }
                };
                break (encoding, pos);
            }
            _ => {
                return Err(format!(
                    "line {line_no}: unknown header keyword {:?}",
                    show_line(keyword.as_bytes())
                ));
            }
        }
    };
    let data_line = line_no;
    let names = fields.ok_or("header has no FIELDS line")?;
    if names.is_empty() {
        return Err("FIELDS lists no field".into());
    }
    let sizes = sizes.ok_or("header has no SIZE line")?;
    let types = types.ok_or("header has no TYPE line")?;
    let counts = counts.unwrap_or_else(|| vec![1; names.len()]);
    for (what, n) in [
        ("SIZE", sizes.len()),
        ("TYPE", types.len()),
        ("COUNT", counts.len()),
    ] {
        if n != names.len() {
            return Err(format!(
                "{what} has {n} entries but FIELDS has {} ({})",
                names.len(),
                names.join(" ")
            ));
        }
    }
    let mut parsed = Vec::with_capacity(names.len());
    for (((name, &size), ty), &count) in names.iter().zip(&sizes).zip(&types).zip(&counts) {
        let num = match (ty.to_ascii_uppercase().as_str(), size) {
            ("F", 4) => Num::F32,
            ("F", 8) => Num::F64,
            ("I", 1) => Num::I8,
            ("I", 2) => Num::I16,
            ("I", 4) => Num::I32,
            ("I", 8) => Num::I64,
            ("U", 1) => Num::U8,
            ("U", 2) => Num::U16,
            ("U", 4) => Num::U32,
            ("U", 8) => Num::U64,
            ("F" | "I" | "U", _) => {
                return Err(format!(
                    "field {name:?}: TYPE {ty} with SIZE {size} is not supported"
                ));
            }
            _ => {
                return Err(format!(
                    "field {name:?}: unknown TYPE {ty:?} (expected F, I or U)"
                ));
            }
        };
        if count == 0 {
            return Err(format!("field {name:?}: COUNT 0"));
        }
        parsed.push(Field {
            name: name.clone(),
            num,
            count,
        });
    }
    let mut xyz = [0; 3];
    for (slot, axis) in xyz.iter_mut().zip(["x", "y", "z"]) {
        let matches: Vec<usize> = (0..parsed.len())
            .filter(|&i| parsed[i].name == axis)
            .collect();
        match matches.as_slice() {
            [i] if parsed[*i].count == 1 => *slot = *i,
            [i] => {
                return Err(format!(
                    "field {axis:?} has COUNT {}, expected 1",
                    parsed[*i].count
                ));
            }
            [] => return Err(format!("no field {axis:?} in FIELDS ({})", names.join(" "))),
            _ => return Err(format!("field {axis:?} appears twice in FIELDS")),
        }
    }
    // Checked: counts come from the file.
    let mut point_size: usize = 0;
    for f in &parsed {
        point_size = f
            .count
            .checked_mul(f.num.size())
            .and_then(|b| point_size.checked_add(b))
            .ok_or_else(|| format!("field {:?}: SIZE × COUNT overflows", f.name))?;
    }
    // v0.5 files may lack WIDTH/HEIGHT: an unorganized cloud of POINTS.
    let width = width
        .or(points)
        .ok_or("header has neither WIDTH nor POINTS")?;
    let height = height.unwrap_or(1);
    let num_pixels = width
        .checked_mul(height)
        .ok_or_else(|| format!("WIDTH × HEIGHT = {width} × {height} overflows"))?;
    let points = points.unwrap_or(num_pixels);
    if num_pixels != points {
        return Err(format!(
            "WIDTH × HEIGHT = {width} × {height} = {num_pixels} but POINTS = {points}"
        ));
    }
    Ok(Header {
        fields: parsed,
        xyz,
        width,
        height,
        points,
        viewpoint: viewpoint.unwrap_or([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
        encoding,
        frame,
        data_start,
        data_line,
    })
}

/// Bytes the binary body must hold: POINTS × point size, checked.
fn body_size(h: &Header) -> Result<usize, String> {
    h.points.checked_mul(h.point_size()).ok_or_else(|| {
        format!(
            "POINTS × point size = {} × {} bytes overflows",
            h.points,
            h.point_size()
        )
    })
}

/// Byte offset of x, y, z within a point record.
fn xyz_offsets(h: &Header) -> [usize; 3] {
    h.xyz.map(|i| h.fields[..i].iter().map(Field::bytes).sum())
}

fn read_binary(bytes: &[u8], h: &Header) -> Result<PointSink, String> {
    let need = body_size(h)?;
    let body = &bytes[h.data_start..];
    if body.len() < need {
        return Err(format!(
            "truncated body: POINTS × point size = {} × {} = {need} bytes expected after byte offset {}, found {}",
            h.points,
            h.point_size(),
            h.data_start,
            body.len()
        ));
    }
    let stride = h.point_size();
    let [ox, oy, oz] = xyz_offsets(h);
    let [nx, ny, nz] = h.xyz.map(|i| h.fields[i].num);
    let mut sink = PointSink::with_capacity(h.points);
    if stride == 0 {
        return Ok(sink);
    }
    for rec in body[..need].chunks_exact(stride) {
        sink.push(
            nx.read(&rec[ox..], false),
            ny.read(&rec[oy..], false),
            nz.read(&rec[oz..], false),
        );
    }
    Ok(sink)
}

/// LZF's largest expansion: a 3-byte back reference yields 264 bytes.
const LZF_MAX_EXPANSION: u64 = 88;

fn read_compressed(bytes: &[u8], h: &Header) -> Result<PointSink, String> {
    let need = body_size(h)?;
    let body = &bytes[h.data_start..];
    if body.len() < 8 {
        return Err(format!(
            "truncated body: binary_compressed needs 8 bytes of sizes at byte offset {}, found {}",
            h.data_start,
            body.len()
        ));
    }
    let compressed = u32::from_le_bytes([body[0], body[1], body[2], body[3]]) as usize;
    let uncompressed = u32::from_le_bytes([body[4], body[5], body[6], body[7]]) as usize;
    let stream_start = h.data_start + 8;
    if compressed > body.len() - 8 {
        return Err(format!(
            "compressed size {compressed} bytes is larger than the rest of the file ({} bytes after byte offset {stream_start})",
            body.len() - 8
        ));
    }
    if uncompressed != need {
        return Err(format!(
            "uncompressed size {uncompressed} bytes (at byte offset {}) does not match POINTS × point size = {} × {} = {need}",
            h.data_start + 4,
            h.points,
            h.point_size()
        ));
    }
    let mut sink = PointSink::with_capacity(0);
    if need == 0 {
        return Ok(sink);
    }
    if uncompressed as u64 > compressed as u64 * LZF_MAX_EXPANSION {
        return Err(format!(
            "LZF stream corrupt: {compressed} compressed bytes cannot expand to {uncompressed}"
        ));
    }
    if uncompressed > i32::MAX as usize {
        // The lzf crate indexes its output with i32.
        return Err(format!(
            "uncompressed size {uncompressed} bytes exceeds the 2 GiB this reader supports"
        ));
    }
    let stream = &body[8..8 + compressed];
    let data = lzf::decompress(stream, uncompressed).map_err(|e| {
        format!(
            "LZF stream corrupt ({e:?}) in the {compressed} bytes from byte offset {stream_start}"
        )
    })?;
    if data.len() != uncompressed {
        return Err(format!(
            "LZF stream corrupt: decompressed to {} bytes, expected {uncompressed} (stream at byte offset {stream_start})",
            data.len()
        ));
    }
    // Fields are stored one after another: all of field 0, then field 1, ...
    let n = h.points;
    let block_start = |i: usize| -> usize { h.fields[..i].iter().map(|f| f.bytes() * n).sum() };
    let [bx, by, bz] = h.xyz.map(block_start);
    let [nx, ny, nz] = h.xyz.map(|i| h.fields[i].num);
    let (sx, sy, sz) = (nx.size(), ny.size(), nz.size());
    let xs = data[bx..bx + sx * n].chunks_exact(sx);
    let ys = data[by..by + sy * n].chunks_exact(sy);
    let zs = data[bz..bz + sz * n].chunks_exact(sz);
    sink = PointSink::with_capacity(n);
    for ((x, y), z) in xs.zip(ys).zip(zs) {
        sink.push(nx.read(x, false), ny.read(y, false), nz.read(z, false));
    }
    Ok(sink)
}

fn read_ascii(bytes: &[u8], h: &Header) -> Result<PointSink, String> {
    let num_values: usize = h.fields.iter().map(|f| f.count).sum();
    // Token index of x, y, z in a line.
    let idx = h
        .xyz
        .map(|i| h.fields[..i].iter().map(|f| f.count).sum::<usize>());
    let nums = h.xyz.map(|i| h.fields[i].num);
    let remaining = bytes.len() - h.data_start;
    // Each value takes at least two bytes (a digit and a separator).
    let mut sink =
        PointSink::with_capacity(h.points.min(remaining / num_values.saturating_mul(2) + 1));
    let mut pos = h.data_start;
    let mut line_no = h.data_line;
    let mut num_read = 0;
    while pos < bytes.len() {
        let (raw, next) = next_line(bytes, pos);
        line_no += 1;
        pos = next;
        let line = std::str::from_utf8(raw)
            .map_err(|_| format!("line {line_no}: data line is not text"))?;
        if line.trim().is_empty() {
            continue;
        }
        if num_read == h.points {
            return Err(format!(
                "line {line_no}: more data lines than POINTS = {}",
                h.points
            ));
        }
        let (xyz, n) = xyz_columns(line, idx);
        if n != num_values {
            return Err(format!(
                "line {line_no}: {n} values, expected {num_values} (FIELDS {})",
                h.fields
                    .iter()
                    .map(|f| f.name.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
        }
        let mut v = [0.0; 3];
        for a in 0..3 {
            v[a] = nums[a].parse(xyz[a]).ok_or_else(|| {
                format!(
                    "line {line_no}: field {:?}: {:?} is not a number",
                    ["x", "y", "z"][a],
                    xyz[a]
                )
            })?;
        }
        sink.push(v[0], v[1], v[2]);
        num_read += 1;
    }
    if num_read < h.points {
        return Err(format!(
            "truncated body: POINTS = {} but only {num_read} data lines",
            h.points
        ));
    }
    Ok(sink)
}
