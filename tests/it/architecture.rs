//! The one-way flow of `../shared/DESIGN.md`, enforced: every `crate::…` path in `src/`
//! (in `use` lines and inline) is checked against the table of what each folder may use.
//! `doc`/`part` (files in, models out) → `wrench` → `measure` → `synth` → `fixture` and
//! `gripper` (the planners) → `report` and `batch` (outputs) → the CLI; the report is drawn
//! from the layout document alone, so it may use `doc` and nothing else.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Root items every module may use (the error type, the bounds on user input, the write
/// sections that defer interrupts while outputs are put in place, the version).
const ROOT_ITEMS: [&str; 6] = ["error", "Error", "Result", "limits", "signals", "VERSION"];

/// What each top-level folder of `src/` may import from the crate (besides itself and
/// [`ROOT_ITEMS`]). `cli` is the binary's; no library folder may import it.
fn allowed() -> BTreeMap<&'static str, Vec<&'static str>> {
    let mut m = BTreeMap::new();
    m.insert("part", vec![]);
    // `doc` and `part` are the first layer (files in, models out); the documents name
    // wrench-space types (`Space`, `Contact`), so `doc` ↔ `wrench` is the one pair that
    // goes both ways.
    m.insert("wrench", vec!["part", "doc"]);
    m.insert("doc", vec!["part", "wrench"]);
    m.insert("measure", vec!["part", "doc", "wrench"]);
    m.insert("synth", vec!["part", "doc", "wrench", "measure"]);
    m.insert("gripper", vec!["part", "doc", "wrench"]);
    m.insert(
        "fixture",
        vec!["part", "doc", "wrench", "measure", "synth", "gripper"],
    );
    m.insert("report", vec!["doc"]);
    m.insert(
        "batch",
        vec![
            "part", "doc", "wrench", "measure", "synth", "fixture", "gripper", "report",
        ],
    );
    m
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read src")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The `crate::NAME` heads used in `text`, outside comments, with their line numbers.
fn crate_paths(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let before = rest[..i].chars().last();
            let after = &rest[i + "crate::".len()..];
            // `clampwise::` or another identifier ending in `crate` is not our crate path.
            if before.is_none_or(|c| !(c.is_alphanumeric() || c == '_')) {
                let head: String = after
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if head.is_empty() {
                    // `use crate::{a, b}`: every head in the braces.
                    if let Some(group) = after.strip_prefix('{') {
                        for item in group.split([',', '}']) {
                            let h: String = item
                                .trim()
                                .chars()
                                .take_while(|c| c.is_alphanumeric() || *c == '_')
                                .collect();
                            if !h.is_empty() {
                                out.push((n + 1, h));
                            }
                        }
                    }
                } else {
                    out.push((n + 1, head));
                }
            }
            rest = after;
        }
    }
    out
}

/// Every import in `src` that the table forbids, as `file:line: folder → head`.
fn violations(src: &Path) -> Vec<String> {
    let table = allowed();
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut out = Vec::new();
    for f in files {
        let rel = f.strip_prefix(src).expect("below src");
        let Some(folder) = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .filter(|_| rel.components().count() > 1)
        else {
            continue; // lib.rs, main.rs, error.rs: the crate root
        };
        let text = std::fs::read_to_string(&f).expect("read file");
        for (line, head) in crate_paths(&text) {
            if head == folder || ROOT_ITEMS.contains(&head.as_str()) {
                continue;
            }
            let ok = match table.get(folder) {
                Some(list) => list.contains(&head.as_str()),
                // The CLI (and any folder not in the table) may use the library, but
                // nothing may use the CLI.
                None => head != "cli",
            };
            let into_cli = head == "cli" && folder != "cli";
            if !ok || into_cli {
                out.push(format!("{}:{line}: {folder} imports {head}", rel.display()));
            }
        }
    }
    out
}

#[test]
fn imports_follow_the_one_way_flow() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let v = violations(&src);
    assert!(
        v.is_empty(),
        "imports against DESIGN.md's flow:\n{}",
        v.join("\n")
    );
}

#[test]
fn the_check_fails_on_a_report_that_reaches_into_the_planner() {
    // The imports `src/report/` had before the planner stages landed.
    let dir = tempfile::tempdir().expect("temp dir");
    let report = dir.path().join("report");
    std::fs::create_dir_all(&report).expect("mkdir");
    std::fs::write(
        report.join("outputs.rs"),
        "use crate::doc::job::JobDoc;\nuse crate::fixture::plan::Plan;\n// use crate::measure::x;\nfn f() { let _ = crate::gripper::hull::convex_hull(&[]); }\n",
    )
    .expect("write");
    let part = dir.path().join("part");
    std::fs::create_dir_all(&part).expect("mkdir");
    std::fs::write(
        part.join("a.rs"),
        "use crate::{error::Result, doc::JobDoc};\n",
    )
    .expect("write");
    let v = violations(dir.path());
    assert_eq!(
        v,
        vec![
            "part/a.rs:1: part imports doc".to_string(),
            "report/outputs.rs:2: report imports fixture".to_string(),
            "report/outputs.rs:4: report imports gripper".to_string(),
        ],
        "{v:?}"
    );
}
