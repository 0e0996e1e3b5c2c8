//! The inputs of a batch: expanding folders, telling job documents from part files, giving
//! every input a stable unique name, and taking a shard.
//!
//! Everything here depends only on the *full* sorted list of inputs, never on the shard, so
//! every shard of a batch agrees on the names and on who plans what.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Component, Path, PathBuf};
use std::str::FromStr;

use crate::{Error, Result};

/// File extensions (lower case) that a folder expansion picks up as job documents.
pub const JOB_EXTENSIONS: &[&str] = &["toml"];
/// File extensions (lower case) that a folder expansion picks up as part files, planned with
/// the template job.
pub const PART_EXTENSIONS: &[&str] = &["step", "stp", "urdf", "stl", "obj", "dxf"];
/// Further part-file extensions accepted when named explicitly on the command line (the
/// job document reads them too), but not picked up from folders.
pub const EXPLICIT_PART_EXTENSIONS: &[&str] = &["gltf", "glb", "json"];

/// What an input is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum InputKind {
    /// A job document (`clampwise.job/1`).
    Job,
    /// A bare part file, planned with the template job.
    Part,
}

/// One input of a batch, with its stable name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BatchInput {
    /// The path as given (folders expanded), normalized: no `.` components, `/` separators.
    pub path: PathBuf,
    /// The path as text: the `input` column of the summary and the sort key.
    pub key: String,
    /// Job document or part file.
    pub kind: InputKind,
    /// The stable unique name: the job's folder below the output folder.
    pub name: String,
}

/// `--shard I/N`: the share `I` (1-based) of `N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1 ≤ index ≤ count.
    pub index: usize,
    /// Number of shards, ≥ 1.
    pub count: usize,
}

impl Shard {
    /// The whole batch (shard 1/1).
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// True when the input at position `i` (0-based) of the sorted list belongs to this
    /// shard: `i mod N = I − 1` (round robin, so shards get similar mixes of inputs).
    pub fn takes(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        let bad =
            || format!("--shard {s:?}: write I/N with 1 ≤ I ≤ N, e.g. 2/3 (shards count from 1)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// Lower-case extension of `path` (empty when none).
fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default()
}

/// The kind of a file by its extension; `explicit` accepts the extra part extensions.
fn kind_of(path: &Path, explicit: bool) -> Option<InputKind> {
    let ext = extension(path);
    if JOB_EXTENSIONS.contains(&ext.as_str()) {
        Some(InputKind::Job)
    } else if PART_EXTENSIONS.contains(&ext.as_str())
        || (explicit && EXPLICIT_PART_EXTENSIONS.contains(&ext.as_str()))
    {
        Some(InputKind::Part)
    } else {
        None
    }
}

/// `path` without `.` components.
fn normalize(path: &Path) -> PathBuf {
    let p: PathBuf = path
        .components()
        .filter(|c| !matches!(c, Component::CurDir))
        .collect();
    if p.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        p
    }
}

fn key_of(path: &Path) -> String {
    path.to_string_lossy().replace('\\', "/")
}

/// Expands the command-line inputs: files are taken as they are (job documents by `.toml`,
/// part files by the part extensions); folders give their files with a recognized extension
/// (not recursively, hidden files skipped). `exclude` (the template job) is left out of
/// folder expansions. The result is sorted by path, without duplicates, and named with
/// [`assign_names`].
///
/// A path that does not exist, a file with an unknown extension, or no input at all is a
/// usage error: nothing runs.
pub fn expand(args: &[PathBuf], exclude: Option<&Path>) -> Result<Vec<BatchInput>> {
    let exclude = exclude.and_then(|p| std::fs::canonicalize(p).ok());
    let mut found: BTreeMap<String, (PathBuf, InputKind)> = BTreeMap::new();
    for arg in args {
        let meta = std::fs::metadata(arg).map_err(|e| {
            Error::Usage(format!(
                "input {}: {e} (give job documents, part files or folders)",
                arg.display()
            ))
        })?;
        if meta.is_dir() {
            let entries = std::fs::read_dir(arg).map_err(|e| Error::io(arg, e))?;
            for entry in entries {
                let entry = entry.map_err(|e| Error::io(arg, e))?;
                let p = entry.path();
                let hidden = entry.file_name().to_string_lossy().starts_with('.');
                if hidden || !p.is_file() {
                    continue;
                }
                if let (Some(x), Ok(c)) = (&exclude, std::fs::canonicalize(&p)) {
                    if *x == c {
                        continue;
                    }
                }
                if let Some(kind) = kind_of(&p, false) {
                    let p = normalize(&p);
                    found.insert(key_of(&p), (p, kind));
                }
            }
        } else {
            let kind = kind_of(arg, true).ok_or_else(|| {
                Error::Usage(format!(
                    "input {}: unknown kind of file; give job documents (.toml) or part files ({})",
                    arg.display(),
                    PART_EXTENSIONS
                        .iter()
                        .chain(EXPLICIT_PART_EXTENSIONS)
                        .map(|e| format!(".{e}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            let p = normalize(arg);
            found.insert(key_of(&p), (p, kind));
        }
    }
    if found.is_empty() {
        return Err(Error::Usage(
            "no inputs: give job documents, part files, or folders holding them".into(),
        ));
    }
    let keys: Vec<String> = found.keys().cloned().collect();
    let names = assign_names(&keys);
    Ok(found
        .into_iter()
        .zip(names)
        .map(|((key, (path, kind)), name)| BatchInput {
            path,
            key,
            kind,
            name,
        })
        .collect())
}

/// Lower-case letters, digits, `-` and `_`; everything else becomes `_`.
fn sanitize(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if t.is_empty() {
        "job".into()
    } else {
        t
    }
}

/// The name parts of a path, most significant last: its folders and its file stem; a job
/// document named `job.toml` is named after its folder (as `clampwise plan` names the job).
fn name_parts(key: &str) -> Vec<String> {
    let p = Path::new(key);
    let mut parts: Vec<String> = p
        .parent()
        .map(|d| {
            d.components()
                .filter_map(|c| match c {
                    Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
                    _ => None,
                })
                .collect()
        })
        .unwrap_or_default();
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let is_job_toml = extension(p) == "toml" && stem.eq_ignore_ascii_case("job");
    if !is_job_toml || parts.is_empty() {
        parts.push(stem);
    }
    parts
}

fn name_of(parts: &[String], k: usize) -> String {
    let k = k.clamp(1, parts.len().max(1));
    let from = parts.len().saturating_sub(k);
    sanitize(&parts[from..].join("-"))
}

/// Stable unique names for sorted input paths: the file stem (or the folder of a
/// `job.toml`), lower case, with characters other than letters, digits, `-` and `_` replaced
/// by `_`. Inputs whose names collide get as many parent folders prefixed as it takes
/// (`a/part.stl`, `b/part.stl` → `a-part`, `b-part`); any collision left after that gets
/// `-2`, `-3`, … in sorted order. The names depend only on the list, so every shard of a
/// batch computes the same ones.
pub fn assign_names(keys: &[String]) -> Vec<String> {
    let parts: Vec<Vec<String>> = keys.iter().map(|k| name_parts(k)).collect();
    let mut depth = vec![1usize; keys.len()];
    loop {
        let names: Vec<String> = (0..keys.len())
            .map(|i| name_of(&parts[i], depth[i]))
            .collect();
        let mut groups: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        for (i, n) in names.iter().enumerate() {
            groups.entry(n.as_str()).or_default().push(i);
        }
        let mut grew = false;
        for members in groups.values().filter(|m| m.len() > 1) {
            for &i in members {
                if depth[i] < parts[i].len() {
                    depth[i] += 1;
                    grew = true;
                }
            }
        }
        if !grew {
            // Number what is left, in sorted order.
            let mut used: BTreeSet<String> = BTreeSet::new();
            let mut out = Vec::with_capacity(names.len());
            for n in names {
                let mut candidate = n.clone();
                let mut k = 2;
                while used.contains(&candidate) {
                    candidate = format!("{n}-{k}");
                    k += 1;
                }
                used.insert(candidate.clone());
                out.push(candidate);
            }
            return out;
        }
    }
}

/// The inputs of `shard`, in order.
pub fn take_shard(inputs: &[BatchInput], shard: Shard) -> Vec<BatchInput> {
    inputs
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.takes(*i))
        .map(|(_, x)| x.clone())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(keys: &[&str]) -> Vec<String> {
        let keys: Vec<String> = keys.iter().map(|s| s.to_string()).collect();
        assign_names(&keys)
    }

    #[test]
    fn names_are_stems_and_job_folders() {
        assert_eq!(
            names(&["examples/bracket/job.toml", "parts/Box 01.stl", "x.dxf"]),
            ["bracket", "box_01", "x"]
        );
    }

    #[test]
    fn collisions_take_parent_folders_then_numbers() {
        assert_eq!(
            names(&["a/part.stl", "b/part.stl", "c/d.stl"]),
            ["a-part", "b-part", "d"]
        );
        assert_eq!(names(&["a/job.toml", "b/a/job.toml"]), ["a", "b-a"]);
        // Same stem, different extension, same folder: numbered.
        assert_eq!(names(&["p/x.obj", "p/x.stl"]), ["p-x", "p-x-2"]);
        // Case differences collide too (case-insensitive file systems).
        let n = names(&["A.stl", "a.stl"]);
        assert_eq!(n, ["a", "a-2"]);
    }

    #[test]
    fn names_are_unique_for_many_inputs() {
        let keys: Vec<String> = (0..300)
            .map(|i| format!("d{}/p{}.stl", i % 7, i % 50))
            .collect();
        let n = assign_names(&keys);
        let set: BTreeSet<&String> = n.iter().collect();
        assert_eq!(set.len(), keys.len());
    }

    #[test]
    fn shards_partition_the_inputs() {
        let s: Shard = "2/3".parse().unwrap_or(Shard::ALL);
        assert_eq!(s, Shard { index: 2, count: 3 });
        for bad in ["0/3", "4/3", "1/0", "x", "1-3", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        for n in 1..6 {
            for i in 0..20 {
                let owners = (1..=n)
                    .filter(|&k| Shard { index: k, count: n }.takes(i))
                    .count();
                assert_eq!(owners, 1);
            }
        }
    }
}
