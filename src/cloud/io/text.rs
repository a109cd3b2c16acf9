//! Text helpers shared by the PCD, PLY and XYZ readers: lines of a byte
//! buffer, header lines, numbers, and the messages of [`CloudError::Malformed`].

use std::path::Path;

use super::error::CloudError;

/// A [`CloudError::Malformed`] for `path`.
pub(crate) fn malformed(path: &Path, message: impl Into<String>) -> CloudError {
    CloudError::Malformed {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Parses a float, naming what it is in the error.
pub(crate) fn parse_f64(token: &str, what: impl FnOnce() -> String) -> Result<f64, String> {
    token
        .parse::<f64>()
        .map_err(|_| format!("{}: {token:?} is not a number", what()))
}

/// The text of a byte-string line for messages (lossy, shortened).
pub(crate) fn show_line(line: &[u8]) -> String {
    let s = String::from_utf8_lossy(line);
    let s = s.trim_end();
    if s.chars().count() > 60 {
        let cut: String = s.chars().take(60).collect();
        format!("{cut}...")
    } else {
        s.to_string()
    }
}

/// Splits `bytes` at the first `\n` at or after `start`: returns the line
/// (without `\n` and a trailing `\r`) and the offset just past the `\n`
/// (or the end of the input).
pub(crate) fn next_line(bytes: &[u8], start: usize) -> (&[u8], usize) {
    let rest = &bytes[start.min(bytes.len())..];
    let (line, next) = match rest.iter().position(|&b| b == b'\n') {
        Some(i) => (&rest[..i], start + i + 1),
        None => (rest, bytes.len()),
    };
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    (line, next)
}

/// The next header line of a PCD or PLY file, as trimmed text, advancing
/// `pos` (byte offset) and `line_no`. `end` names what closes the header,
/// for the message when the bytes run out; `hint` is added to the message
/// for a line that is not text.
pub(crate) fn next_header_line<'a>(
    bytes: &'a [u8],
    pos: &mut usize,
    line_no: &mut usize,
    end: &str,
    hint: &str,
) -> Result<&'a str, String> {
    if *pos >= bytes.len() {
        return Err(format!("header ends after {line_no} lines without {end}"));
    }
    let (raw, next) = next_line(bytes, *pos);
    *line_no += 1;
    let line = std::str::from_utf8(raw).map_err(|_| {
        format!(
            "line {line_no} (byte offset {pos}): header line is not text{hint}: {:?}",
            show_line(raw)
        )
    })?;
    *pos = next;
    Ok(line.trim())
}

/// The tokens of an ascii data line at the columns of x, y and z (`""` for a
/// column past the end), and how many whitespace-separated tokens the line has.
pub(crate) fn xyz_columns(line: &str, columns: [usize; 3]) -> ([&str; 3], usize) {
    let mut xyz = [""; 3];
    let mut n = 0;
    for (k, token) in line.split_ascii_whitespace().enumerate() {
        for a in 0..3 {
            if columns[a] == k {
                xyz[a] = token;
            }
        }
        n = k + 1;
    }
    (xyz, n)
}
