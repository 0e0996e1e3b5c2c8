//! The review report (`report.html`): for every example job, planned into a temp dir, the
//! report is well-formed HTML (a strict tag-balance and entity check written here), holds
//! every section, references nothing outside itself, and its headline figures are those of
//! `layout.json`; `clampwise report` rebuilds the same bytes; part files are re-read and a
//! changed one is flagged; bad input exits 2 naming the file and place; and headless
//! Chromium renders a non-blank page without console errors.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use clampwise::doc::grasp::ForceModelName;
use clampwise::doc::layout::LayoutDoc;
use clampwise::report::html::SECTION_IDS;

use super::common::{clampwise, copy_example, have_external, root, stderr, stdout};

// ---------------------------------------------------------------------------------------
// A small strict HTML checker.

/// HTML void elements (no end tag).
const VOID: &[&str] = &[
    "area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track",
    "wbr",
];

/// Attributes that load or link to a resource.
const URL_ATTRIBUTES: &[&str] = &[
    "href",
    "xlink:href",
    "src",
    "srcset",
    "action",
    "formaction",
    "poster",
    "data",
    "background",
    "cite",
    "ping",
    "manifest",
];

/// One start tag.
#[derive(Debug, Clone)]
struct Tag {
    name: String,
    attrs: BTreeMap<String, String>,
}

/// What the checker found: start tags in order and the text of `<style>` blocks.
#[derive(Debug, Default)]
struct Parsed {
    tags: Vec<Tag>,
    styles: Vec<String>,
}

impl Parsed {
    fn by_id(&self, id: &str) -> Option<&Tag> {
        self.tags
            .iter()
            .find(|t| t.attrs.get("id").map(String::as_str) == Some(id))
    }

    fn value(&self, id: &str) -> Option<&str> {
        self.by_id(id)
            .and_then(|t| t.attrs.get("data-value"))
            .map(String::as_str)
    }

    fn number(&self, id: &str) -> f64 {
        let v = self
            .value(id)
            .unwrap_or_else(|| panic!("no element with id {id} and a data-value"));
        v.parse()
            .unwrap_or_else(|e| panic!("{id}: data-value {v:?} is not a number: {e}"))
    }
}

fn check_entities(text: &str, at: usize) -> Result<(), String> {
    for (i, _) in text.match_indices('&') {
        let rest = &text[i + 1..];
        let end = rest
            .find(';')
            .ok_or_else(|| format!("bare & at byte {}", at + i))?;
        let name = &rest[..end];
        let ok = (!name.is_empty()
            && name.len() < 12
            && name.chars().all(|c| c.is_ascii_alphanumeric()))
            || name
                .strip_prefix("#x")
                .is_some_and(|h| !h.is_empty() && h.chars().all(|c| c.is_ascii_hexdigit()))
            || name
                .strip_prefix('#')
                .is_some_and(|d| !d.is_empty() && d.chars().all(|c| c.is_ascii_digit()));
        if !ok {
            return Err(format!("bad entity &{name}; at byte {}", at + i));
        }
    }
    Ok(())
}

/// Parses `s` strictly: every non-void element closed in order (or self-closed), quoted
/// attributes, no duplicate attributes, valid entities, no stray `<`, unique ids.
fn parse_html(s: &str) -> Result<Parsed, String> {
    if !s.starts_with("<!DOCTYPE html>") {
        return Err("does not start with <!DOCTYPE html>".into());
    }
    let b = s.as_bytes();
    let mut out = Parsed::default();
    let mut stack: Vec<String> = Vec::new();
    let mut i = 0;
    let mut text_start = 0;
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        check_entities(&s[text_start..i], text_start)?;
        if s[i..].starts_with("<!--") {
            let end = s[i..].find("-->").ok_or("unclosed comment")?;
            i += end + 3;
        } else if s[i..].starts_with("<!") {
            let end = s[i..].find('>').ok_or("unclosed declaration")?;
            i += end + 1;
        } else if s[i..].starts_with("</") {
            let end = s[i..].find('>').ok_or("unclosed end tag")?;
            let name = s[i + 2..i + end].trim().to_ascii_lowercase();
            match stack.pop() {
                Some(open) if open == name => {}
                other => {
                    return Err(format!(
                        "</{name}> at byte {i} closes {:?}",
                        other.unwrap_or_else(|| "nothing".into())
                    ))
                }
            }
            i += end + 1;
        } else if b.get(i + 1).is_some_and(|c| c.is_ascii_alphabetic()) {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'-' || b[j] == b':') {
                j += 1;
            }
            let name = s[i + 1..j].to_ascii_lowercase();
            let mut attrs = BTreeMap::new();
            let self_closing;
            loop {
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if j >= b.len() {
                    return Err(format!("unclosed <{name}> at byte {i}"));
                }
                if s[j..].starts_with("/>") {
                    self_closing = true;
                    j += 2;
                    break;
                }
                if b[j] == b'>' {
                    self_closing = false;
                    j += 1;
                    break;
                }
                let a0 = j;
                while j < b.len() && !b[j].is_ascii_whitespace() && !b"=/>\"'<".contains(&b[j]) {
                    j += 1;
                }
                if a0 == j {
                    return Err(format!("bad attribute in <{name}> at byte {j}"));
                }
                let aname = s[a0..j].to_ascii_lowercase();
                let mut value = String::new();
                if b.get(j) == Some(&b'=') {
                    j += 1;
                    if b.get(j) != Some(&b'"') {
                        return Err(format!(
                            "unquoted attribute {aname} in <{name}> at byte {j}"
                        ));
                    }
                    let end = s[j + 1..].find('"').ok_or("unclosed attribute value")?;
                    value = s[j + 1..j + 1 + end].to_string();
                    if value.contains('<') {
                        return Err(format!("< in attribute {aname} of <{name}>"));
                    }
                    check_entities(&value, j)?;
                    j += end + 2;
                }
                if attrs.insert(aname.clone(), value).is_some() {
                    return Err(format!(
                        "duplicate attribute {aname} in <{name}> at byte {i}"
                    ));
                }
            }
            if name == "style" || name == "script" {
                let close = format!("</{name}>");
                let end = s[j..].find(&close).ok_or(format!("unclosed <{name}>"))?;
                if name == "style" {
                    out.styles.push(s[j..j + end].to_string());
                }
                out.tags.push(Tag { name, attrs });
                i = j + end + close.len();
                text_start = i;
                continue;
            }
            if !self_closing && !VOID.contains(&name.as_str()) {
                stack.push(name.clone());
            }
            out.tags.push(Tag { name, attrs });
            i = j;
        } else {
            return Err(format!("stray < at byte {i}"));
        }
        text_start = i;
    }
    check_entities(&s[text_start..], text_start)?;
    if !stack.is_empty() {
        return Err(format!("unclosed elements at the end: {stack:?}"));
    }
    let mut ids = BTreeMap::new();
    for t in &out.tags {
        if let Some(id) = t.attrs.get("id") {
            if ids.insert(id.clone(), ()).is_some() {
                return Err(format!("duplicate id {id:?}"));
            }
        }
    }
    for need in ["html", "head", "body", "title", "style"] {
        if !out.tags.iter().any(|t| t.name == need) {
            return Err(format!("no <{need}>"));
        }
    }
    Ok(out)
}

/// No resource outside the document: every URL-bearing attribute is a fragment (`#…`), no
/// elements that fetch (`link`, `script`, `img`, `iframe`, `object`, `embed`), and in CSS
/// every `url(` is a fragment and there is no `@import`. (The SVG namespace in `xmlns` is
/// a name, not a fetch, and is not a URL attribute.)
fn external_references(p: &Parsed) -> Vec<String> {
    let mut bad = Vec::new();
    for t in &p.tags {
        if [
            "link", "script", "img", "iframe", "object", "embed", "audio", "video",
        ]
        .contains(&t.name.as_str())
        {
            bad.push(format!("<{}> element", t.name));
        }
        for (k, v) in &t.attrs {
            if URL_ATTRIBUTES.contains(&k.as_str()) && !v.starts_with('#') {
                bad.push(format!("<{} {k}=\"{v}\">", t.name));
            }
            if k == "style" || k.starts_with("on") {
                if k.starts_with("on") {
                    bad.push(format!("<{} {k}>", t.name));
                }
                bad.extend(css_references(v));
            }
        }
    }
    for s in &p.styles {
        bad.extend(css_references(s));
    }
    bad
}

fn css_references(css: &str) -> Vec<String> {
    let mut bad = Vec::new();
    let lower = css.to_ascii_lowercase();
    if lower.contains("@import") {
        bad.push("@import in CSS".into());
    }
    for (i, _) in lower.match_indices("url(") {
        let v = lower[i + 4..].trim_start_matches(['"', '\'', ' ']);
        if !v.starts_with('#') {
            bad.push(format!("CSS url({})", &v[..v.len().min(40)]));
        }
    }
    bad
}

#[test]
fn the_checker_catches_what_it_should() {
    let ok = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"/><title>t &amp; u</title><style>a{}</style></head><body><p id=\"x\" data-value=\"1\">a<br>b</p><svg><circle r=\"1\"/><path marker-end=\"url(#m)\"/></svg></body></html>";
    let p = parse_html(ok).expect("well-formed");
    assert_eq!(p.value("x"), Some("1"));
    assert!(external_references(&p).is_empty());
    for bad in [
        "<!DOCTYPE html><html><head></head><body><p></div></body></html>",
        "<!DOCTYPE html><html><head><title>a & b</title><style></style></head><body></body></html>",
        "<!DOCTYPE html><html><head><title>a</title><style></style></head><body><p class=x></p></body></html>",
        "<!DOCTYPE html><html><head><title>a</title><style></style></head><body><p>",
        "<!DOCTYPE html><html><head><title>a</title><style></style></head><body><p id=\"a\"></p><p id=\"a\"></p></body></html>",
        "<!DOCTYPE html><html><head><title>1 < 2</title><style></style></head><body></body></html>",
    ] {
        assert!(parse_html(bad).is_err(), "accepted: {bad}");
    }
    let ext = parse_html("<!DOCTYPE html><html><head><title>a</title><style>b{background:url(https://x.org/a.png)}</style></head><body><a href=\"//cdn.x/y\">y</a><img src=\"http://x/a.png\"/></body></html>").expect("parses");
    assert_eq!(
        external_references(&ext).len(),
        4,
        "{:?}",
        external_references(&ext)
    );
}

// ---------------------------------------------------------------------------------------
// Plans and reports.

fn examples() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("examples"))
        .expect("examples/")
        .filter_map(|e| e.ok())
        .map(|e| e.path().join("job.toml"))
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// Plans `job` into `out`; returns the exit code.
fn plan_into(job: &Path, out: &Path) -> i32 {
    let o = clampwise(
        &[
            "plan",
            job.to_str().expect("utf-8"),
            "-o",
            out.to_str().expect("utf-8"),
        ],
        None,
    );
    let code = o.status.code().unwrap_or(-1);
    assert!(
        code == 0 || code == 1,
        "plan {}: exit {code}: {}",
        job.display(),
        stderr(&o)
    );
    code
}

/// The figures of the report against those of `layout.json`.
fn check_figures(name: &str, p: &Parsed, doc: &LayoutDoc) {
    let status = serde_json::to_value(doc.status).expect("status");
    assert_eq!(p.value("status"), status.as_str(), "{name}: status");
    assert_eq!(
        p.number("element-count") as usize,
        doc.elements.len(),
        "{name}"
    );
    assert_eq!(
        p.value("seed"),
        Some(doc.seed.to_string().as_str()),
        "{name}: seed"
    );
    for (i, b) in doc.bodies.iter().enumerate() {
        assert_eq!(
            p.number(&format!("ell-{i}")),
            b.characteristic_length,
            "{name}: ℓ"
        );
    }
    // Exact equality: the report prints the shortest round-trip form of the value it holds;
    // both sides are read from the same text with the same reader, up to the last ulp.
    let same = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    match &doc.quality {
        Some(q) => {
            assert!(same(p.number("quality-value"), q.value), "{name}: quality");
            assert!(same(p.number("quality-lower"), q.lower), "{name}: lower");
            assert!(same(p.number("quality-upper"), q.upper), "{name}: upper");
            assert!(same(p.number("loss-factor"), q.loss_factor), "{name}: loss");
            if doc.status == clampwise::doc::layout::LayoutStatus::Ok {
                // The force budget, recomputed here from the layout: the smallest rating
                // (sum, groups) or the smallest rating per contact (max).
                let budget = doc
                    .elements
                    .iter()
                    .filter_map(|e| {
                        let r = e.rated_force?;
                        let n = doc
                            .contacts
                            .iter()
                            .filter(|c| c.source == e.id)
                            .count()
                            .max(1);
                        Some(match q.force_model {
                            ForceModelName::Max => r / n as f64,
                            _ => r,
                        })
                    })
                    .fold(f64::INFINITY, f64::min);
                let budget = if budget.is_finite() { budget } else { 1.0 };
                assert!(same(p.number("force-budget"), budget), "{name}: budget");
                if p.by_id("headline-torque-0").is_some() {
                    for (j, b) in doc.bodies.iter().enumerate() {
                        let x = q.value * budget;
                        assert!(
                            same(p.number(&format!("headline-force-{j}")), x),
                            "{name}: X"
                        );
                        assert!(
                            same(
                                p.number(&format!("headline-torque-{j}")),
                                x * b.characteristic_length
                            ),
                            "{name}: Y"
                        );
                    }
                }
            }
        }
        None => assert_eq!(p.value("quality-value"), Some("none"), "{name}"),
    }
    for (k, ft) in doc.force_targets.iter().enumerate() {
        assert!(
            same(p.number(&format!("utilization-{k}")), ft.utilization),
            "{name}"
        );
    }
    if let Some(e) = &doc.ellipsoid {
        assert!(
            same(p.number("ellipsoid-value"), e.value),
            "{name}: ellipsoid"
        );
    }
    if let Some(n) = &doc.nasty {
        assert!(same(p.number("nasty-value"), n.value), "{name}: nasty");
    }
}

/// Plans one example, checks its report, and rebuilds it with `clampwise report`.
fn check_example(name: &str) {
    let job = root().join("examples").join(name).join("job.toml");
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path();
    plan_into(&job, out);
    let layout_file = out.join("layout.json");
    let doc = LayoutDoc::read(&layout_file).expect("layout.json");
    let report_file = out.join("report.html");
    let html = std::fs::read_to_string(&report_file)
        .unwrap_or_else(|e| panic!("{name}: plan wrote no report.html: {e}"));
    let p = parse_html(&html).unwrap_or_else(|e| panic!("{name}: report.html: {e}"));
    for id in SECTION_IDS {
        let t = p
            .by_id(id)
            .unwrap_or_else(|| panic!("{name}: no section id={id}"));
        assert_eq!(t.name, "section", "{name}: {id}");
    }
    let ext = external_references(&p);
    assert!(ext.is_empty(), "{name}: external references {ext:?}");
    check_figures(name, &p, &doc);
    // The drawing is layout.svg's, drawn from the layout: the same elements inline.
    let svg_text = std::fs::read_to_string(out.join("layout.svg")).expect("layout.svg");
    let inlined = clampwise::report::html::inline_svg(&svg_text).expect("plain drawing");
    assert!(
        html.contains(inlined.trim_end()),
        "{name}: drawing differs from layout.svg"
    );
    assert!(p
        .tags
        .iter()
        .any(|t| t.name == "g"
            && t.attrs.get("id").map(String::as_str) == Some("drawing-title-block")));
    // Planar jobs draw the wrench space with the nearest facet.
    if let (clampwise::wrench::Space::Planar, Some(q)) = (doc.space, doc.quality.as_ref()) {
        assert_eq!(
            p.tags
                .iter()
                .filter(|t| t.attrs.get("class").map(String::as_str) == Some("facet"))
                .count(),
            3 * doc.bodies.len(),
            "{name}: one facet per projection"
        );
        let r = p.number("wrench-space-measure");
        assert!(
            (r - q.value).abs() <= 1e-6 * q.value,
            "{name}: recomputed {r} vs {}",
            q.value
        );
    }
    if doc.tradeoff.is_empty() {
        assert!(p.by_id("tradeoff-none").is_some(), "{name}");
    } else {
        assert!(p.by_id("tradeoff-chart").is_some(), "{name}");
    }
    if doc.gripper.is_none() {
        assert!(p.by_id("no-gripper").is_some(), "{name}");
    } else {
        assert!(p.by_id("gripper-program").is_some(), "{name}");
    }
    // `clampwise report` rebuilds the same bytes, beside the layout and with -o.
    let first = std::fs::read(&report_file).expect("report");
    std::fs::remove_file(&report_file).expect("remove");
    let o = clampwise(&["report", layout_file.to_str().expect("utf-8")], None);
    assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
    assert_eq!(
        std::fs::read(&report_file).expect("rebuilt"),
        first,
        "{name}: bytes differ"
    );
    let other = out.join("again.html");
    let o = clampwise(
        &[
            "report",
            layout_file.to_str().expect("utf-8"),
            "-o",
            other.to_str().expect("utf-8"),
            "--json",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("--json");
    assert_eq!(v["bytes"].as_u64(), Some(first.len() as u64));
    assert_eq!(
        std::fs::read(&other).expect("-o"),
        first,
        "{name}: -o bytes differ"
    );
    // layout.json copied alone into an empty folder: the same bytes, parts section filled.
    let alone = tempfile::tempdir().expect("temp dir");
    let copy = alone.path().join("layout.json");
    std::fs::copy(&layout_file, &copy).expect("copy layout");
    let o = clampwise(&["report", copy.to_str().expect("utf-8")], None);
    assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
    assert_eq!(
        std::fs::read(alone.path().join("report.html")).expect("report alone"),
        first,
        "{name}: report from the layout alone differs"
    );
    for part in &doc.parts {
        let info = part
            .inspect
            .as_ref()
            .unwrap_or_else(|| panic!("{name}: part {} has no inspection", part.id));
        for b in &info.bodies {
            assert!(
                html.contains(&format!("<td class=\"n\">{}</td>", b.faces)),
                "{name}: inspect face count {} of {} not shown",
                b.faces,
                b.name
            );
        }
        if let Some(pr) = &info.profile {
            assert!(
                html.contains(&format!("<td class=\"n\">{}</td>", pr.vertices.len())),
                "{name}: profile vertex count not shown"
            );
        }
    }
}

#[test]
fn report_of_every_example() {
    let jobs = examples();
    let names: Vec<String> = jobs
        .iter()
        .map(|p| {
            p.parent()
                .and_then(Path::file_name)
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
        .collect();
    for need in ["assembly", "bracket", "infeasible", "profile"] {
        assert!(names.iter().any(|n| n == need), "example {need} missing");
    }
    for n in &names {
        check_example(n);
    }
}

#[test]
fn report_reads_no_file_beside_the_layout() {
    // The part file changed and layout.svg gone after planning: the report is the same
    // bytes, drawn from what layout.json recorded (inspection figures, hashes, drawing).
    let (_dir, job) = copy_example("infeasible");
    let out = job.parent().expect("dir").join("out");
    plan_into(&job, &out);
    let layout = out.join("layout.json");
    let first = std::fs::read(out.join("report.html")).expect("report");
    let doc = LayoutDoc::read(&layout).expect("layout");
    let n_tri = clampwise::part::load(
        &job.with_file_name("cylinder.stl"),
        &clampwise::part::LoadOptions::default(),
    )
    .expect("cylinder")
    .bodies[0]
        .mesh
        .triangles
        .len();
    let html = String::from_utf8(first.clone()).expect("utf-8");
    assert!(
        html.contains(&format!("<td class=\"n\">{n_tri}</td>")),
        "inspect face count {n_tri} not shown"
    );
    let sha = &doc
        .inputs
        .iter()
        .find(|f| f.path == "cylinder.stl")
        .expect("part input")
        .sha256;
    assert!(html.contains(sha.as_str()), "the part's hash is shown");
    let stl = job.with_file_name("cylinder.stl");
    std::fs::remove_file(&stl).expect("rm");
    std::fs::remove_file(out.join("layout.svg")).expect("rm svg");
    let o = clampwise(&["report", layout.to_str().expect("utf-8")], None);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(out.join("report.html")).expect("report"),
        first
    );
}

#[test]
fn bad_input_exits_2_with_file_and_place() {
    let dir = tempfile::tempdir().expect("temp dir");
    let missing = dir.path().join("nope.json");
    let o = clampwise(&["report", missing.to_str().expect("utf-8")], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope.json"), "{}", stderr(&o));

    let broken = dir.path().join("broken.json");
    std::fs::write(
        &broken,
        "{\n  \"format\": \"clampwise.layout/1\",\n  \"status\": \n}",
    )
    .expect("write");
    let o = clampwise(&["report", broken.to_str().expect("utf-8")], None);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("broken.json") && e.contains('4'),
        "names file and line: {e}"
    );

    // A layout whose bounds do not hold: the place is named.
    let (tmp, job) = copy_example("infeasible");
    let out = tmp.path().join("out");
    plan_into(&job, &out);
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("layout.json")).expect("read"))
            .expect("json");
    v["table"]["pitch"] = serde_json::json!(-1.0);
    let bad = out.join("bad.json");
    std::fs::write(&bad, serde_json::to_string_pretty(&v).expect("json")).expect("write");
    let o = clampwise(&["report", bad.to_str().expect("utf-8")], None);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("bad.json") && e.contains("table.pitch"), "{e}");
    assert!(!out.join("bad.html").exists());
}

// ---------------------------------------------------------------------------------------
// A real browser.

fn find_chromium() -> Option<PathBuf> {
    let names = ["chromium", "chromium-browser", "google-chrome"];
    let path = std::env::var_os("PATH").unwrap_or_default();
    for d in std::env::split_paths(&path) {
        for n in names {
            let p = d.join(n);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Runs Chromium headless with a time limit; returns (stdout, stderr).
fn run_chromium(exe: &Path, profile: &Path, extra: &[String], url: &str) -> (String, String) {
    let mut c = Command::new(exe);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--disable-extensions",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        "--enable-logging=stderr",
        "--v=0",
        "--window-size=1200,2000",
    ]);
    c.arg(format!("--user-data-dir={}", profile.display()));
    c.args(extra);
    c.arg(url);
    let dir = tempfile::tempdir().expect("temp dir");
    let (so, se) = (dir.path().join("out"), dir.path().join("err"));
    c.stdout(Stdio::from(
        std::fs::File::create(&so).expect("stdout file"),
    ));
    c.stderr(Stdio::from(
        std::fs::File::create(&se).expect("stderr file"),
    ));
    let mut child = c.spawn().expect("start chromium");
    let t0 = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    (
        std::fs::read_to_string(&so).unwrap_or_default(),
        std::fs::read_to_string(&se).unwrap_or_default(),
    )
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    if bytes.len() < 24 || &bytes[..8] != b"\x89PNG\r\n\x1a\n" || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let be = |o: usize| u32::from_be_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    Some((be(16), be(20)))
}

#[test]
fn chromium_renders_the_report() {
    let exe = find_chromium();
    if !have_external(
        "chromium (headless browser for the report test)",
        exe.is_some(),
    ) {
        return;
    }
    let exe = exe.expect("chromium");
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out");
    plan_into(&root().join("examples/profile/job.toml"), &out);
    let report = out.join("report.html");
    assert!(report.is_file());
    let blank = dir.path().join("blank.html");
    std::fs::write(
        &blank,
        "<!DOCTYPE html><html><head><title>blank</title></head><body></body></html>",
    )
    .expect("write");
    let url = |p: &Path| format!("file://{}", p.canonicalize().expect("path").display());

    let shot = |page: &Path, png: &Path| {
        let profile = tempfile::tempdir().expect("profile");
        let (_, err) = run_chromium(
            &exe,
            profile.path(),
            &[format!("--screenshot={}", png.display())],
            &url(page),
        );
        let bytes = std::fs::read(png)
            .unwrap_or_else(|e| panic!("no screenshot ({e}); chromium said: {err}"));
        (bytes, err)
    };
    let (blank_png, _) = shot(&blank, &dir.path().join("blank.png"));
    let (png, err) = shot(&report, &dir.path().join("report.png"));
    assert_eq!(png_size(&png), Some((1200, 2000)), "a 1200×2000 PNG");
    assert_eq!(png_size(&blank_png), Some((1200, 2000)));
    // A blank page compresses to almost nothing; the report's text and drawings do not.
    assert!(
        png.len() > 4 * blank_png.len() && png.len() > 20_000,
        "screenshot looks blank: {} bytes (blank page: {} bytes)",
        png.len(),
        blank_png.len()
    );
    let console: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught") || l.contains("Refused to"))
        .collect();
    assert!(console.is_empty(), "console messages: {console:?}");

    // The DOM as the browser built it holds every section.
    let profile = tempfile::tempdir().expect("profile");
    let (dom, err) = run_chromium(
        &exe,
        profile.path(),
        &["--dump-dom".to_string()],
        &url(&report),
    );
    for id in SECTION_IDS {
        assert!(
            dom.contains(&format!("<section id=\"{id}\">")),
            "DOM lacks {id}: {err}"
        );
    }
    assert!(dom.contains("<svg"), "inline SVG in the DOM");
    assert!(!err.contains("Uncaught"), "{err}");
}
