//! What every document reader shares: format tags, length units, error places (line and
//! column from byte offsets, field paths from TOML spans), a problem collector and the
//! deterministic JSON writer.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::error::{Error, Problem, Result};

/// Collects problems (geo-style validation: every problem, not just the first).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Problems(pub Vec<Problem>);

impl Problems {
    /// An empty collection.
    pub fn new() -> Self {
        Problems(Vec::new())
    }

    /// Records one problem at `place`.
    pub fn push(&mut self, place: impl Into<String>, message: impl Into<String>) {
        self.0.push(Problem {
            place: place.into(),
            message: message.into(),
        });
    }

    /// True when a problem was recorded at `place` or inside it (`place.x`, `place[i]`).
    pub fn has_at(&self, place: &str) -> bool {
        self.0.iter().any(|p| {
            p.place == place
                || p.place.starts_with(&format!("{place}."))
                || p.place.starts_with(&format!("{place}["))
        })
    }

    /// Checks that every number of `v` is finite (`place[i]: not a number` otherwise) and
    /// that there are `len` of them when `len` is given.
    pub fn finite_vec(&mut self, place: &str, v: &[f64], len: Option<usize>) {
        if let Some(n) = len {
            if v.len() != n {
                self.push(place, format!("has {} numbers, expected {n}", v.len()));
            }
        }
        for (i, x) in v.iter().enumerate() {
            if x.is_nan() {
                self.push(format!("{place}[{i}]"), "not a number");
            } else if !x.is_finite() {
                self.push(format!("{place}[{i}]"), "not a finite number");
            }
        }
    }

    /// Checks a unit vector: finite and of length 1 within
    /// [`crate::wrench::NORMAL_LENGTH_TOLERANCE`].
    pub fn unit_vec(&mut self, place: &str, v: &[f64], len: usize) {
        let before = self.0.len();
        self.finite_vec(place, v, Some(len));
        if self.0.len() == before {
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (n - 1.0).abs() > crate::wrench::NORMAL_LENGTH_TOLERANCE {
                self.push(
                    place,
                    format!("has length {n}; normals must be unit vectors (normalize it)"),
                );
            }
        }
    }

    /// Checks `x` is finite and `> 0`.
    pub fn positive(&mut self, place: &str, x: f64) {
        if x.is_nan() {
            self.push(place, "not a number");
        } else if !(x.is_finite() && x > 0.0) {
            self.push(place, format!("is {x}; it must be a finite number > 0"));
        }
    }

    /// Checks `x` is finite and `≥ 0`.
    pub fn non_negative(&mut self, place: &str, x: f64) {
        if x.is_nan() {
            self.push(place, "not a number");
        } else if !(x.is_finite() && x >= 0.0) {
            self.push(place, format!("is {x}; it must be a finite number ≥ 0"));
        }
    }

    /// Checks that every number of `v` has magnitude at most `max` (and is finite).
    pub fn bounded_vec(&mut self, place: &str, v: &[f64], max: f64) {
        for (i, x) in v.iter().enumerate() {
            if let Some(m) = crate::limits::magnitude_problem(*x, max) {
                self.push(format!("{place}[{i}]"), m);
            }
        }
    }

    /// Checks that `x` is finite and in `[lo, hi]`.
    pub fn in_range(&mut self, place: &str, x: f64, lo: f64, hi: f64) {
        if let Some(m) = crate::limits::range_problem(x, lo, hi) {
            self.push(place, m);
        }
    }

    /// Checks that the count `n` is at most `max`.
    pub fn at_most(&mut self, place: &str, n: usize, max: usize) {
        if let Some(m) = crate::limits::count_problem(n, max) {
            self.push(place, m);
        }
    }

    /// Adds the problems of another collection, with `prefix` prepended to their places.
    pub fn extend_prefixed(&mut self, prefix: &str, other: Vec<Problem>) {
        for p in other {
            let place = match (prefix.is_empty(), p.place.is_empty()) {
                (true, _) => p.place,
                (false, true) => prefix.to_string(),
                (false, false) if p.place.starts_with('[') => format!("{prefix}{}", p.place),
                (false, false) => format!("{prefix}.{}", p.place),
            };
            self.0.push(Problem {
                place,
                message: p.message,
            });
        }
    }

    /// `Ok(())` when empty, else [`Error::Invalid`] naming `file`.
    pub fn into_result(self, file: &Path) -> Result<()> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(Error::Invalid {
                file: file.display().to_string(),
                problems: self.0,
            })
        }
    }
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let mut line = 1;
    let mut col = 1;
    for (i, ch) in text.char_indices() {
        if i >= offset {
            break;
        }
        if ch == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
    }
    (line, col)
}

/// The problem for a JSON syntax or schema error, with its line and column.
pub fn json_problem(e: &serde_json::Error) -> Problem {
    // serde_json appends " at line L column C" to its message; keep only the message.
    let msg = e.to_string();
    let msg = match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg,
    };
    Problem {
        place: format!("line {}, column {}", e.line(), e.column()),
        message: msg,
    }
}

/// The error for a JSON document that does not parse or does not fit its type.
pub fn json_error(e: &serde_json::Error, file: &Path) -> Error {
    let p = json_problem(e);
    Error::input(file, p.place, p.message)
}

/// The problem for a TOML syntax or schema error: the field path (from the error's span,
/// when the document parses) and the line and column.
pub fn toml_problem(e: &toml::de::Error, text: &str) -> Problem {
    let message = e.message().trim().to_string();
    match e.span() {
        Some(span) => {
            let (line, col) = line_col(text, span.start);
            let path = toml_path_at(text, span.start);
            match path {
                Some(p) if !p.is_empty() => Problem {
                    place: p,
                    message: format!("{message} (line {line}, column {col})"),
                },
                _ => Problem {
                    place: format!("line {line}, column {col}"),
                    message,
                },
            }
        }
        None => Problem {
            place: String::new(),
            message,
        },
    }
}

/// The error for a TOML document that does not parse or does not fit its type.
pub fn toml_error(e: &toml::de::Error, text: &str, file: &Path) -> Error {
    let p = toml_problem(e, text);
    Error::input(file, p.place, p.message)
}

/// The field path (`parts[1].pose.rpy[2]`) of the innermost key or value of a TOML
/// document that contains byte `offset`; `None` when the text does not parse.
pub fn toml_path_at(text: &str, offset: usize) -> Option<String> {
    let root = DeTable::parse(text).ok()?;
    let mut path = String::new();
    walk_table(root.get_ref(), offset, &mut path);
    Some(path)
}

fn walk_table(t: &DeTable<'_>, offset: usize, path: &mut String) {
    for (k, v) in t.iter() {
        let ks = k.span();
        let vs = v.span();
        let in_key = ks.start <= offset && offset < ks.end.max(ks.start + 1);
        let in_val = vs.start <= offset && offset < vs.end.max(vs.start + 1);
        if in_key || in_val {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(k.get_ref());
            if in_val {
                walk_value(v, offset, path);
            }
            return;
        }
    }
    // Arrays of tables and dotted tables have spans at their headers only: look inside.
    for (k, v) in t.iter() {
        let before = path.len();
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(k.get_ref());
        if walk_value_deep(v, offset, path) {
            return;
        }
        path.truncate(before);
    }
}

fn walk_value(v: &Spanned<DeValue<'_>>, offset: usize, path: &mut String) {
    match v.get_ref() {
        DeValue::Table(t) => walk_table(t, offset, path),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                let s = item.span();
                if s.start <= offset && offset < s.end.max(s.start + 1) {
                    let _ = write!(path, "[{i}]");
                    walk_value(item, offset, path);
                    return;
                }
            }
            for (i, item) in a.iter().enumerate() {
                let before = path.len();
                let _ = write!(path, "[{i}]");
                if walk_value_deep(item, offset, path) {
                    return;
                }
                path.truncate(before);
            }
        }
        _ => {}
    }
}

/// Looks for `offset` inside the children of a table or array whose own span may not
/// cover them; true when found (and `path` extended).
fn walk_value_deep(v: &Spanned<DeValue<'_>>, offset: usize, path: &mut String) -> bool {
    match v.get_ref() {
        DeValue::Table(t) => {
            let before = path.len();
            walk_table(t, offset, path);
            path.len() != before
        }
        DeValue::Array(a) => {
            let before = path.len();
            walk_value(v, offset, path);
            let _ = a;
            path.len() != before
        }
        _ => {
            let s = v.span();
            s.start <= offset && offset < s.end.max(s.start + 1)
        }
    }
}

/// Checks a `format` tag against the one this build reads.
pub fn check_format(found: Option<&str>, expected: &str, file: &Path) -> Result<()> {
    match found {
        Some(f) if f == expected => Ok(()),
        Some(f) => Err(unknown_format(f, expected, file)),
        None => Err(Error::input(
            file,
            "format",
            format!("missing; write format = {expected:?}"),
        )),
    }
}

/// The error for an unknown `format` tag, naming the versions this build reads.
pub fn unknown_format(found: &str, expected: &str, file: &Path) -> Error {
    Error::input(
        file,
        "format",
        format!("unknown format {found:?}; this build reads {expected:?}"),
    )
    .with_hint(format!(
        "a newer clampwise may read {found:?}; otherwise write format = {expected:?}"
    ))
}

/// Pretty JSON with a trailing newline, the way every clampwise document is written
/// (keys in declaration order, floats printed by serde_json's shortest round-trip form,
/// so equal values give identical bytes).
/// A value with a NaN or infinite number is refused (a bug: [`Error::Numeric`] naming the
/// field), since JSON cannot hold one and the document would not read back.
pub fn to_json_pretty<T: Serialize>(value: &T) -> Result<String> {
    refuse_non_finite(value)?;
    let mut s = serde_json::to_string_pretty(value)
        .map_err(|e| Error::numeric("doc::to_json_pretty", e.to_string()))?;
    s.push('\n');
    Ok(s)
}

/// Lower-case hex of a SHA-256 digest.
pub fn sha256_hex(digest: &[u8]) -> String {
    let mut s = String::with_capacity(2 * digest.len());
    for b in digest {
        let _ = write!(s, "{b:02x}");
    }
    s
}

/// Lower-case hex SHA-256 of a file's bytes (how every input and output is hashed).
pub fn sha256_file(path: &Path) -> Result<String> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    Ok(sha256_hex(&Sha256::digest(&bytes)))
}

/// Fails with [`Error::Numeric`] naming the field when `value` holds a NaN or infinite
/// number (see [`super::finite`]).
pub fn refuse_non_finite<T: Serialize + ?Sized>(value: &T) -> Result<()> {
    match super::finite::first_non_finite(value) {
        None => Ok(()),
        Some(at) => Err(Error::numeric(
            "JSON writer",
            format!("{at}: a number that is not finite cannot be written (a bug: please report it with the input)"),
        )),
    }
}

/// Reads a file to a string, naming it in the error.
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

/// Writes `text` to `path` through a temporary name in the same folder, renamed when
/// complete (nothing half-written; a failure removes the temporary file). A SIGINT,
/// SIGTERM or SIGHUP meanwhile waits for the rename (see [`crate::signals`]).
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let _section = crate::signals::WriteSection::enter();
    let done = std::fs::write(&tmp, text)
        .map_err(|e| Error::io(&tmp, e))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let t = "ab\ncd\n";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 4), (2, 2));
    }

    #[test]
    fn toml_paths_reach_array_elements() {
        let t = "format = \"x\"\n[[parts]]\nid = \"a\"\n[[parts]]\nid = \"b\"\npose = { xyz = [1, 2, 3] }\n";
        let off = t.find("3]").unwrap();
        assert_eq!(toml_path_at(t, off).unwrap(), "parts[1].pose.xyz[2]");
        let off = t.find("\"b\"").unwrap();
        assert_eq!(toml_path_at(t, off).unwrap(), "parts[1].id");
    }
}
