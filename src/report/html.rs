//! The review report: one self-contained HTML file (inline SVG and CSS, no scripts, no
//! network fetches), rendered from the layout document alone (no file beside it is read,
//! nothing is recomputed), printable and readable without the tool.
//!
//! Sections, each with a stable id ([`SECTION_IDS`]): `summary` (status, the headline
//! quality with its bounds and what it means in newtons and newton-metres, elements,
//! warnings), `parts` (what `clampwise inspect` reported for each part file at planning,
//! with its SHA-256), `part-contacts`, `layout` (the top-view drawing of `layout.svg`, drawn
//! from the layout), `bill` (bill of elements with bore
//! coordinates), `contacts`, `forces` (force targets per load case with ratings and
//! utilization), `tradeoff` (quality against number of elements), `wrench-space` (planar
//! jobs: projections of the feasible wrench set like Fig. 2.2 of the thesis, nearest facet
//! marked), `gripper` and `assumptions`.
//!
//! ## What the headline means
//! The quality ρ is computed with contact forces bounded by the force model with unit
//! budget (`sum`: all contact forces together ≤ 1 N; `max`: each contact ≤ 1 N; `groups`:
//! each group ≤ 1 N), for wrenches `[f, τ/ℓ]` (τ about the body's torque reference, ℓ
//! its characteristic length). The measures are positively homogeneous, so with a budget
//! of `F` newtons the resisted set scales by `F`. The report picks the largest budget that
//! keeps **every rated element within its rating** ([`force_budget`]): `sum` and `groups`
//! — the smallest rated force (an element's force is at most the budget); `max` — the
//! smallest rated force divided by that element's number of contacts. Then for the `ball`
//! measure any load with `|f|² + (|τ|/ℓ)² ≤ (ρF)²` is resisted: a pure force up to
//! `X = ρ·F` N or a pure torque up to `Y = ρ·F·ℓ` N·m. Supports from the table have no
//! rating (the table is taken as rigid). The friction discretization makes ρ a certified
//! lower bound of the true value (the true one is at most `upper / loss_factor`).
//!
//! ## Determinism
//! The document is normalized through its own JSON form first (see [`normalized`]), so
//! `clampwise plan` (rendering the layout in memory) and `clampwise report` (rendering the
//! parsed `layout.json`) write the same bytes. Numbers for people go through
//! [`plot::num`]; machine-readable copies of the headline figures are in `data-value`
//! attributes printed with [`plot::exact`]. No dates, no absolute paths.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::plot::{self, coord, esc, exact, num, Chart};
use super::svg;
use crate::doc::grasp::{ForceModelName, ModelName};
use crate::doc::job::MeasureName;
use crate::doc::layout::Space;
use crate::doc::layout::{GripperResult, LayoutDoc, LayoutStatus, Quality, LAYOUT_FORMAT};
use crate::Result;

/// The ids of the report's sections, in document order.
pub const SECTION_IDS: [&str; 12] = [
    "summary",
    "parts",
    "part-contacts",
    "layout",
    "bill",
    "contacts",
    "locating",
    "forces",
    "tradeoff",
    "wrench-space",
    "gripper",
    "assumptions",
];

/// Most JSON round trips [`normalized`] makes before giving up on a fixed point.
const MAX_NORMALIZE_ROUNDS: usize = 8;

/// Renders `report.html` from the layout document alone.
pub fn render(layout: &LayoutDoc) -> Result<String> {
    let l = normalized(layout)?;
    let mut h = String::with_capacity(64 * 1024);
    let title = format!("{} — fixture review", l.job);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"/>\n<meta name=\"generator\" content=\"{} {}\"/>\n<title>{}</title>\n<style>{}</style>\n</head>\n<body>\n",
        esc(&l.tool.name),
        esc(&l.tool.version),
        esc(&title),
        CSS
    );
    let _ = writeln!(
        h,
        "<header><h1>{}</h1><p class=\"sub\">Fixture layout review · kit {} · written by {} {} from <code>layout.json</code> ({})</p></header>",
        esc(&l.job),
        esc(&l.kit),
        esc(&l.tool.name),
        esc(&l.tool.version),
        esc(&l.format)
    );
    h.push_str("<nav><ol>");
    for (id, name) in SECTION_IDS.iter().zip(SECTION_TITLES) {
        let _ = write!(h, "<li><a href=\"#{id}\">{}</a></li>", esc(name));
    }
    h.push_str("</ol></nav>\n<main>\n");
    summary(&mut h, &l);
    parts(&mut h, &l);
    part_contacts(&mut h, &l);
    drawing(&mut h, &l);
    bill(&mut h, &l);
    contacts(&mut h, &l);
    locating_access(&mut h, &l);
    forces(&mut h, &l);
    tradeoff(&mut h, &l);
    wrench_space(&mut h, &l);
    gripper(&mut h, &l);
    assumptions(&mut h, &l);
    h.push_str("</main>\n<footer><p>Self-contained report: no scripts, no external resources. Lengths are shown in millimetres; <code>layout.json</code> holds metres.</p></footer>\n</body>\n</html>\n");
    Ok(h)
}

const SECTION_TITLES: [&str; 12] = [
    "Summary",
    "Parts",
    "Part–part contacts",
    "Layout drawing",
    "Bill of elements",
    "Contacts",
    "Locating and access",
    "Force targets",
    "Trade-off",
    "Wrench space",
    "Gripper",
    "Assumptions",
];

const CSS: &str = "
:root{--ink:#1b1f24;--mute:#5b6470;--line:#d0d7de;--ok:#1a7f37;--bad:#b42318;--warn:#9a6700}
*{box-sizing:border-box}
body{font:14px/1.45 system-ui,-apple-system,'Segoe UI',Roboto,Helvetica,Arial,sans-serif;color:var(--ink);margin:0 auto;max-width:1100px;padding:16px 24px;background:#fff}
h1{font-size:26px;margin:4px 0}h2{font-size:20px;border-bottom:2px solid var(--line);padding-bottom:4px;margin-top:28px}h3{font-size:16px;margin:16px 0 6px}
.sub,.note{color:var(--mute)}
nav ol{columns:3;margin:8px 0;padding-left:22px}
table{border-collapse:collapse;margin:6px 0 12px;font-size:13px}
th,td{border:1px solid var(--line);padding:3px 7px;text-align:left;vertical-align:top}
th{background:#f3f5f7}
.swatch{display:inline-block;width:1.1em;height:1.1em;vertical-align:middle;border:1px solid #555;margin-right:.4em}
td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
code{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:12px}
.badge{display:inline-block;padding:1px 8px;border-radius:10px;color:#fff;font-weight:600}
.badge.ok{background:var(--ok)}.badge.infeasible,.badge.bad{background:var(--bad)}.badge.warn{background:var(--warn)}
.headline{font-size:16px;border-left:4px solid var(--ok);background:#f6fbf7;padding:8px 12px;margin:10px 0}
.headline.infeasible{border-left-color:var(--bad);background:#fdf4f3}
.warn{color:var(--warn)}.bad{color:var(--bad)}.good{color:var(--ok)}
ul.warnings li{color:var(--warn)}
figure{margin:8px 0 14px;break-inside:avoid;page-break-inside:avoid}
figcaption{color:var(--mute);font-size:12px}
.drawing svg{max-width:100%;height:auto;border:1px solid var(--line)}
svg.chart{max-width:100%;height:auto;font-family:inherit}
.panels{display:flex;flex-wrap:wrap;gap:10px}
.bar{display:inline-block;height:10px;background:var(--ok);vertical-align:middle}
.bar.over{background:var(--bad)}
@media print{
 body{max-width:none;padding:0;font-size:10pt}
 nav{display:none}
 h2{break-after:avoid;page-break-after:avoid}
 section{break-before:auto}
 tr{break-inside:avoid;page-break-inside:avoid}
 a{color:inherit;text-decoration:none}
 .headline{background:none}
}
";

/// The layout through its own JSON form until it no longer changes, so that rendering a
/// document in memory and rendering it after writing and re-reading give the same bytes
/// even where the JSON reader is off by an ulp.
pub fn normalized(layout: &LayoutDoc) -> Result<LayoutDoc> {
    let file = Path::new("layout.json");
    let mut cur = layout.clone();
    for _ in 0..MAX_NORMALIZE_ROUNDS {
        let next = LayoutDoc::parse_only(&cur.to_json()?, file)?;
        if next == cur {
            break;
        }
        cur = next;
    }
    Ok(cur)
}

/// The SVG element of a drawing file, for inlining: the XML declaration dropped; `None`
/// when the text is not a plain drawing (scripts, event handlers, foreign objects or
/// references outside the document).
pub fn inline_svg(text: &str) -> Option<String> {
    let start = text.find("<svg")?;
    let end = text.rfind("</svg>")? + "</svg>".len();
    if end <= start {
        return None;
    }
    let s = &text[start..end];
    let lower = s.to_ascii_lowercase();
    let forbidden = [
        "<script",
        "<foreignobject",
        "javascript:",
        "<iframe",
        "<image",
        "<use",
        "@import",
        "<!entity",
    ];
    if forbidden.iter().any(|f| lower.contains(f)) {
        return None;
    }
    // Event handler attributes (` onload=` …) and references that are not fragments.
    let bytes = lower.as_bytes();
    for (i, _) in lower.match_indices(" on") {
        let rest = &lower[i + 3..];
        let name_len = rest.bytes().take_while(|b| b.is_ascii_alphabetic()).count();
        if name_len > 0 && rest.as_bytes().get(name_len) == Some(&b'=') {
            return None;
        }
    }
    for key in ["href=\"", "src=\"", "url("] {
        for (i, _) in lower.match_indices(key) {
            let v = &bytes[i + key.len()..];
            if v.first() != Some(&b'#') {
                return None;
            }
        }
    }
    Some(prefix_ids(s))
}

/// Prefix of the ids inside the inlined drawing, so they cannot clash with the report's
/// own (`layout.svg` has groups called `parts`, `contacts`, …).
pub const DRAWING_ID_PREFIX: &str = "drawing-";

/// The drawing with every `id` and fragment reference prefixed by [`DRAWING_ID_PREFIX`].
fn prefix_ids(svg_text: &str) -> String {
    svg_text
        .replace(" id=\"", &format!(" id=\"{DRAWING_ID_PREFIX}"))
        .replace("url(#", &format!("url(#{DRAWING_ID_PREFIX}"))
        .replace("href=\"#", &format!("href=\"#{DRAWING_ID_PREFIX}"))
}

// ---------------------------------------------------------------------------------------
// Helpers.

fn mm(v: f64) -> String {
    svg::fmt_mm(v * 1000.0)
}

fn mm3(p: &[f64; 3]) -> String {
    format!("{}, {}, {}", mm(p[0]), mm(p[1]), mm(p[2]))
}

fn vec3(p: &[f64; 3]) -> String {
    format!("{}, {}, {}", num(p[0]), num(p[1]), num(p[2]))
}

fn model_name(m: ModelName) -> &'static str {
    match m {
        ModelName::Frictionless => "frictionless",
        ModelName::Coulomb => "coulomb",
        ModelName::Soft => "soft",
    }
}

fn force_model_name(m: ForceModelName) -> &'static str {
    match m {
        ForceModelName::Sum => "sum",
        ForceModelName::Max => "max",
        ForceModelName::Groups => "groups",
    }
}

fn body_name(l: &LayoutDoc, b: usize) -> String {
    l.bodies
        .get(b)
        .map_or_else(|| format!("body {b}"), |x| x.id.clone())
}

/// A figure with a machine-readable copy.
fn fig(id: &str, v: f64, unit: &str) -> String {
    format!(
        "<span class=\"fig\" id=\"{}\" data-value=\"{}\">{}</span>{}",
        esc(id),
        exact(v),
        esc(&num(v)),
        if unit.is_empty() {
            String::new()
        } else {
            format!("\u{a0}{}", esc(unit))
        }
    )
}

fn section_open(h: &mut String, id: &str) {
    let title = SECTION_IDS
        .iter()
        .position(|s| *s == id)
        .map_or(id, |i| SECTION_TITLES[i]);
    let _ = write!(h, "<section id=\"{id}\">\n<h2>{}</h2>\n", esc(title));
}

fn section_close(h: &mut String) {
    h.push_str("</section>\n");
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

// ---------------------------------------------------------------------------------------
// What the quality means in newtons.

/// The contact-force budget `F` (N) that keeps every rated element within its rating under
/// the layout's force model, with the element that sets it; `None` when no element has a
/// rating or the layout has no quality. See the module docs.
pub fn force_budget(l: &LayoutDoc) -> Option<(f64, String)> {
    l.force_budget
        .clone()
        .or_else(|| l.compute_force_budget())
        .map(|b| (b.newtons, b.element))
}

/// The headline load figures per body: `(force X in N, torque Y in N·m)` for a quality
/// value `rho` with force budget `budget` (N): `X = ρ·F`, `Y = ρ·F·ℓ_j`.
pub fn headline_loads(l: &LayoutDoc, rho: f64, budget: f64) -> Vec<(f64, f64)> {
    l.bodies
        .iter()
        .map(|b| (rho * budget, rho * budget * b.characteristic_length))
        .collect()
}

fn meaning(l: &LayoutDoc, q: &Quality) -> String {
    let mut s = String::new();
    let planar = l.space == Space::Planar;
    let (budget, unit_note) = match force_budget(l) {
        Some((f, id)) => {
            let rule = match q.force_model {
                ForceModelName::Sum => format!(
                    "the total of all contact forces kept within F = {} N, the rated force of {} (the smallest rating), so no element exceeds its rating",
                    num(f),
                    esc(&id)
                ),
                ForceModelName::Groups => format!(
                    "each element's contact forces kept within F = {} N, the rated force of {} (the smallest rating)",
                    num(f),
                    esc(&id)
                ),
                ForceModelName::Max => format!(
                    "each contact's force kept within F = {} N (the rated force of {} shared by its contacts, the smallest such share)",
                    num(f),
                    esc(&id)
                ),
            };
            (f, rule)
        }
        None => (
            1.0,
            "per newton of contact force (F = 1 N: no element of this layout states a rated force)"
                .to_string(),
        ),
    };
    let _ = write!(
        s,
        "<p>Contact forces are bounded by the <b>{}</b> model; with {} the quality ρ = {} means:</p>",
        force_model_name(q.force_model),
        unit_note,
        esc(&num(q.value))
    );
    let _ = write!(
        s,
        "<p class=\"note\">Force budget {}.</p>",
        fig("force-budget", budget, "N")
    );
    let rho = q.value;
    let loads = headline_loads(l, rho, budget);
    let force_words = if planar {
        "a force in the table plane"
    } else {
        "a force in any direction"
    };
    let torque_words = if planar {
        "a torque about the vertical axis"
    } else {
        "a torque about any axis"
    };
    let reference = match q.measure {
        MeasureName::Ellipsoid => "the optimal reference point c of the ellipsoid measure",
        _ => "the body's torque reference",
    };
    let intro = match q.measure {
        MeasureName::Ball | MeasureName::Ellipsoid => {
            if l.bodies.len() > 1 {
                "A load on any <b>one</b> part (the others unloaded) is resisted when it lies inside the ellipse (|f|/X)² + (|τ|/Y)² ≤ 1:"
            } else {
                "Any load inside the ellipse (|f|/X)² + (|τ|/Y)² ≤ 1 is resisted:"
            }
        }
        MeasureName::BallK => {
            "Loads on <b>every part at the same time</b> are resisted when each part's load lies inside its ellipse (|f|/X)² + (|τ|/Y)² ≤ 1:"
        }
        MeasureName::Axes => {
            "A load along one axis is resisted up to the figures below (and any load whose components, torques divided by ℓ, add up in absolute value to at most X):"
        }
        MeasureName::Nasty => {
            "A push along the inward surface normal, at any point of every part at once, is resisted up to X:"
        }
        MeasureName::Task => "",
    };
    if q.measure == MeasureName::Task {
        let _ = write!(
            s,
            "<p class=\"headline-words\">The job's load cases are resisted with a safety factor of {} (ρ·F): every load case may be multiplied by this factor before any element exceeds its rating.</p>",
            fig("headline-factor", rho * budget, "")
        );
    }
    if !intro.is_empty() {
        let _ = write!(s, "<p>{intro}</p><ul class=\"headline-loads\">");
        for (j, (x, y)) in loads.iter().enumerate() {
            let b = &l.bodies[j];
            if q.measure == MeasureName::Nasty {
                let _ = write!(
                    s,
                    "<li>on part <b>{}</b>: a push of up to {}</li>",
                    esc(&b.id),
                    fig(&format!("headline-force-{j}"), *x, "N")
                );
            } else {
                let _ = write!(
                    s,
                    "<li>the fixture resists any load up to {} ({force_words}) and up to {} ({torque_words}, about {reference}) on part <b>{}</b> <span class=\"note\">(ℓ = {} mm)</span></li>",
                    fig(&format!("headline-force-{j}"), *x, "N"),
                    fig(&format!("headline-torque-{j}"), *y, "N·m"),
                    esc(&b.id),
                    mm(b.characteristic_length)
                );
            }
        }
        s.push_str("</ul>");
    }
    let _ = write!(
        s,
        "<p class=\"note\">These figures are certified lower bounds: the friction cones are discretized conservatively (loss factor {}), so the true quality lies between {} and {} (upper bound ÷ loss factor). Supports on the table are taken as rigid and unrated.</p>",
        esc(&num(q.loss_factor)),
        esc(&num(q.lower)),
        esc(&num(q.upper / q.loss_factor.max(f64::MIN_POSITIVE)))
    );
    s
}

// ---------------------------------------------------------------------------------------
// Sections.

fn summary(h: &mut String, l: &LayoutDoc) {
    section_open(h, "summary");
    let status = match l.status {
        LayoutStatus::Ok => "ok",
        LayoutStatus::Infeasible => "infeasible",
    };
    h.push_str("<table class=\"kv\">");
    let _ = write!(
        h,
        "<tr><th>Job</th><td>{}</td></tr><tr><th>Status</th><td><span class=\"badge {status}\" id=\"status\" data-value=\"{status}\">{status}</span></td></tr>",
        esc(&l.job)
    );
    if let Some(r) = &l.reason {
        let _ = write!(h, "<tr><th>Reason</th><td>{}</td></tr>", esc(r));
    }
    let _ = write!(
        h,
        "<tr><th>Space</th><td>{}</td></tr><tr><th>Kit</th><td>{}</td></tr><tr><th>Parts / bodies</th><td>{} / {}</td></tr>",
        if l.space == Space::Planar { "planar (wrenches [fx, fy, τz/ℓ])" } else { "spatial (wrenches [f, τ/ℓ])" },
        esc(&l.kit),
        l.parts.len(),
        l.bodies.len()
    );
    match &l.quality {
        Some(q) => {
            let _ = write!(
                h,
                "<tr><th>Quality</th><td><b>{}</b> <span class=\"note\">({} measure, {} force model, {})</span></td></tr><tr><th>Bounds</th><td>{} ≤ ρ ≤ {} · {}</td></tr>",
                fig("quality-value", q.value, ""),
                esc(q.measure.name()),
                force_model_name(q.force_model),
                esc(&q.method),
                fig("quality-lower", q.lower, ""),
                fig("quality-upper", q.upper, ""),
                if q.exact { "exact" } else { "not exact: the gap is the solver's" }
            );
        }
        None => h.push_str("<tr><th>Quality</th><td><span id=\"quality-value\" data-value=\"none\">none</span> <span class=\"note\">(no closure layout was found)</span></td></tr>"),
    }
    if let Some(e) = &l.ellipsoid {
        let _ = write!(
            h,
            "<tr><th>Ellipsoid measure</th><td>{} <span class=\"note\">[{}, {}], frame-independent (§2.3)</span></td></tr>",
            fig("ellipsoid-value", e.value, ""),
            esc(&num(e.lower)),
            esc(&num(e.upper))
        );
    }
    if let Some(n) = &l.nasty {
        let _ = write!(
            h,
            "<tr><th>Nasty-finger measure</th><td>{} <span class=\"note\">[{}, {}] (§2.1.1)</span></td></tr>",
            fig("nasty-value", n.value, ""),
            esc(&num(n.lower)),
            esc(&num(n.upper))
        );
    }
    let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
    for e in &l.elements {
        *kinds.entry(e.kind.as_str()).or_default() += 1;
    }
    let kinds_s: Vec<String> = kinds
        .iter()
        .map(|(k, n)| format!("{n} × {}", esc(k)))
        .collect();
    let _ = write!(
        h,
        "<tr><th>Elements</th><td><span id=\"element-count\" data-value=\"{}\">{}</span>{}</td></tr>",
        l.elements.len(),
        l.elements.len(),
        if kinds_s.is_empty() { String::new() } else { format!(": {}", kinds_s.join(", ")) }
    );
    let dropped: Vec<String> = l
        .dropped
        .iter()
        .map(|(k, v)| format!("{v} {}", esc(k)))
        .collect();
    let _ = write!(
        h,
        "<tr><th>Candidates</th><td>{} considered; dropped: {}</td></tr>",
        l.candidates,
        if dropped.is_empty() {
            "none".to_string()
        } else {
            dropped.join(", ")
        }
    );
    if let Some(loc) = &l.locating {
        let _ = write!(
            h,
            "<tr><th>Deterministic locating</th><td>{} <span class=\"note\">(locators fix the position: {}; clamps push toward the locators: {}){}</span></td></tr>",
            if loc.deterministic { "<span class=\"good\">yes</span>" } else { "<span class=\"warn\">no</span>" },
            yes_no(loc.locators_fix_position),
            yes_no(loc.clamps_toward_locators),
            loc.note.as_ref().map(|n| format!(" {}", esc(n))).unwrap_or_default()
        );
    }
    h.push_str("</table>\n");
    match (&l.quality, l.status) {
        (Some(q), LayoutStatus::Ok) => {
            let _ = write!(h, "<div class=\"headline\">{}</div>", meaning(l, q));
        }
        (q, _) => {
            let _ = write!(
                h,
                "<div class=\"headline infeasible\"><p><b>This layout does not immobilize the parts.</b> {}</p>{}</div>",
                esc(l.reason.as_deref().unwrap_or("")),
                q.as_ref().map(|q| format!("<p>Best quality reached: {} ({} measure).</p>", esc(&num(q.value)), esc(q.measure.name()))).unwrap_or_default()
            );
        }
    }
    if !l.twists.is_empty() {
        h.push_str("<h3>What can still move</h3><table><tr><th>Body</th><th>Twist</th><th>In words</th></tr>");
        for t in &l.twists {
            let tw: Vec<String> = t.twist.iter().map(|v| num(*v)).collect();
            let _ = write!(
                h,
                "<tr><td>{}</td><td><code>[{}]</code></td><td>{}</td></tr>",
                esc(&body_name(l, t.body)),
                esc(&tw.join(", ")),
                esc(t.description.as_deref().unwrap_or(""))
            );
        }
        h.push_str("</table>");
    }
    h.push_str("<h3>Warnings</h3>");
    if l.warnings.is_empty() {
        h.push_str("<p class=\"note\" id=\"no-warnings\">None.</p>");
    } else {
        h.push_str("<ul class=\"warnings\">");
        for w in &l.warnings {
            let _ = write!(h, "<li>{}</li>", esc(w));
        }
        h.push_str("</ul>");
    }
    section_close(h);
}

fn parts(h: &mut String, l: &LayoutDoc) {
    section_open(h, "parts");
    h.push_str("<p class=\"note\">What <code>clampwise inspect</code> reported for each part file when the layout was planned (recorded in <code>layout.json</code> with the file's SHA-256); followed by the poses and frames the layout uses.</p>");
    for p in &l.parts {
        let sha = l
            .inputs
            .iter()
            .find(|f| f.path == p.source)
            .map(|f| f.sha256.as_str())
            .unwrap_or("not recorded");
        let _ = write!(
            h,
            "<h3>{} <span class=\"note\">({})</span></h3><p>File <code>{}</code>, SHA-256 <code class=\"file-check\">{}</code></p>",
            esc(&p.id),
            esc(&p.source),
            esc(&p.source),
            esc(sha)
        );
        let Some(info) = &p.inspect else {
            h.push_str("<p class=\"warn\">The layout records no inspection figures for this part (written by an older clampwise): plan it again to see them.</p>");
            continue;
        };
        let _ = write!(
            h,
            "<p>{} file, input units {}, reported in metres (shown in mm).</p>",
            esc(&info.kind),
            esc(&info.units)
        );
        if let Some(pr) = &info.profile {
            let _ = write!(
                h,
                "<table><tr><th>Profile vertices</th><th>Area</th><th>Centroid</th><th>Convex</th></tr><tr><td class=\"n\">{}</td><td class=\"n\">{} mm²</td><td class=\"n\">{}, {} mm</td><td>{}</td></tr></table>",
                pr.vertices.len(),
                num(pr.area * 1e6),
                mm(pr.centroid[0]),
                mm(pr.centroid[1]),
                yes_no(pr.convex)
            );
        }
        if !info.bodies.is_empty() {
            h.push_str("<table><tr><th>Body</th><th>Geometry</th><th>Vertices</th><th>Faces</th><th>Volume (cm³)</th><th>Centre of mass (mm)</th><th>Bounding box (mm)</th><th>ℓ (mm)</th><th>Closed</th><th>Mass (kg)</th><th>Colour</th></tr>");
            for b in &info.bodies {
                let bbox = b
                    .bbox
                    .map(|[lo, hi]| format!("{} … {}", mm3(&lo), mm3(&hi)))
                    .unwrap_or_default();
                let _ = write!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
                    esc(&b.name),
                    esc(&b.geometry),
                    b.vertices,
                    b.faces,
                    num(b.volume * 1e6),
                    mm3(&b.center_of_mass),
                    bbox,
                    mm(b.characteristic_length),
                    yes_no(b.watertight),
                    b.mass.map(num).unwrap_or_else(|| "—".into()),
                    color_cell(b.color.as_ref())
                );
            }
            h.push_str("</table>");
        }
        let warns: Vec<&String> = info
            .warnings
            .iter()
            .chain(info.bodies.iter().flat_map(|b| b.warnings.iter()))
            .collect();
        if !warns.is_empty() {
            h.push_str("<ul class=\"warnings\">");
            for w in warns {
                let _ = write!(h, "<li>{}</li>", esc(w));
            }
            h.push_str("</ul>");
        }
    }
    h.push_str("<h3>Poses on the table</h3><table><tr><th>Part</th><th>Bodies</th><th>Position (mm)</th><th>Roll, pitch, yaw (°)</th><th>Resting face</th><th>Mass (kg)</th></tr>");
    for p in &l.parts {
        let bodies: Vec<String> = p.bodies.iter().map(|b| body_name(l, *b)).collect();
        let rpy = p.pose.rpy.map(f64::to_degrees);
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td><td class=\"n\">{}</td></tr>",
            esc(&p.id),
            esc(&bodies.join(", ")),
            mm3(&p.pose.xyz),
            vec3(&rpy),
            p.resting_face
                .as_ref()
                .map(|r| format!("#{} (normal {})", r.index, vec3(&r.normal)))
                .unwrap_or_else(|| "—".into()),
            p.mass.map(num).unwrap_or_else(|| "—".into())
        );
    }
    h.push_str("</table><h3>Bodies</h3><table><tr><th>#</th><th>Body</th><th>Part</th><th>Colour</th><th>Torque reference (mm)</th><th>ℓ (mm)</th></tr>");
    for (i, b) in l.bodies.iter().enumerate() {
        let _ = write!(
            h,
            "<tr><td class=\"n\">{i}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
            esc(&b.id),
            esc(&b.part),
            color_cell(b.color.as_ref()),
            mm3(&b.torque_reference),
            mm(b.characteristic_length)
        );
        for c in &b.components {
            let _ = write!(
                h,
                "<tr><td></td><td class=\"note\">↳ {}</td><td class=\"note\">fastened into {}</td><td>{}</td><td></td><td></td></tr>",
                esc(&c.name),
                esc(&b.id),
                color_cell(c.color.as_ref())
            );
        }
    }
    if l.bodies.iter().any(|b| b.color.is_some()) {
        h.push_str("<p class=\"note\">Colours are the part file's own (STEP presentation styles): one per body — the solid's style, else its shell's, else the colour most of its faces carry.</p>");
    }
    h.push_str("</table>");
    section_close(h);
}

/// A colour swatch with its `#rrggbb`, or a dash when the file gives no colour.
fn color_cell(c: Option<&[f64; 3]>) -> String {
    match c {
        Some(c) => {
            let hex = crate::doc::layout::hex_color(c);
            format!("<span class=\"swatch\" style=\"background:{hex}\" title=\"{hex}\"></span><code>{hex}</code>")
        }
        None => "—".into(),
    }
}

fn part_contacts(h: &mut String, l: &LayoutDoc) {
    section_open(h, "part-contacts");
    if l.part_contacts.is_empty() {
        h.push_str("<p>No part–part contacts: ");
        h.push_str(if l.bodies.len() > 1 {
            "the bodies do not touch within the job's tolerance.</p>"
        } else {
            "a single body.</p>"
        });
    } else {
        h.push_str("<p class=\"note\">The normal is the inward normal of the first body; the second feels the reaction.</p><table><tr><th>#</th><th>Body</th><th>Against</th><th>Point (mm)</th><th>Normal</th><th>Model</th><th>μ</th></tr>");
        for (i, c) in l.part_contacts.iter().enumerate() {
            let _ = write!(
                h,
                "<tr><td class=\"n\">{i}</td><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td><td class=\"n\">{}</td></tr>",
                esc(&body_name(l, c.bodies[0])),
                esc(&body_name(l, c.bodies[1])),
                mm3(&c.point),
                vec3(&c.normal),
                model_name(c.model),
                num(c.mu)
            );
        }
        h.push_str("</table>");
    }
    section_close(h);
}

fn drawing(h: &mut String, l: &LayoutDoc) {
    section_open(h, "layout");
    let body = svg::write_svg(&svg::svg_from_layout(l, svg::layout_info(l)))
        .split_once("<svg")
        .map(|(_, rest)| prefix_ids(&format!("<svg{rest}")))
        .unwrap_or_default();
    let _ = write!(
        h,
        "<figure class=\"drawing\">{}<figcaption>Top view, to scale (1 drawing unit = 1 mm): the drawing of <code>layout.svg</code>, drawn from <code>layout.json</code>.</figcaption></figure>",
        body.trim_end()
    );
    section_close(h);
}

fn bill(h: &mut String, l: &LayoutDoc) {
    section_open(h, "bill");
    if l.bill.is_empty() {
        h.push_str("<p>No elements.</p>");
    } else {
        h.push_str("<table><tr><th>Kit entry</th><th>Count</th><th>Description</th></tr>");
        for b in &l.bill {
            let _ = write!(
                h,
                "<tr><td><code>{}</code></td><td class=\"n\">{}</td><td>{}</td></tr>",
                esc(&b.kit_entry),
                b.count,
                esc(&b.description)
            );
        }
        h.push_str("</table>");
    }
    if !l.elements.is_empty() {
        let _ = write!(
            h,
            "<h3>Elements and bores</h3><p class=\"note\">Bore [i, j] is at (i·{p}, j·{p}) mm from bore [0, 0]; orientation about the bore axis, 0° = the element's +x along the table's +x.</p><table><tr><th>Id</th><th>Kind</th><th>Kit entry</th><th>Bore [i, j]</th><th>Bore x, y (mm)</th><th>Orientation (°)</th><th>Rated force (N)</th><th>Cost</th><th>Contacts</th></tr>",
            p = mm(l.table.pitch)
        );
        for e in &l.elements {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td><code>{}</code></td><td class=\"n\">[{}, {}]</td><td class=\"n\">{}, {}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                esc(&e.id),
                esc(&e.kind),
                esc(&e.kit_entry),
                e.bore[0],
                e.bore[1],
                mm(e.position[0]),
                mm(e.position[1]),
                num(e.orientation_deg),
                e.rated_force.map(num).unwrap_or_else(|| "—".into()),
                num(e.cost),
                e.contacts.len()
            );
        }
        h.push_str("</table>");
    }
    section_close(h);
}

fn contacts(h: &mut String, l: &LayoutDoc) {
    section_open(h, "contacts");
    let _ = write!(
        h,
        "<p class=\"note\">Every contact the quality was computed from ({} in all), world frame; the normal is the inward normal of the body, the direction the contact pushes.</p>",
        l.contacts.len()
    );
    if !l.contacts.is_empty() {
        h.push_str("<table><tr><th>#</th><th>Source</th><th>Body</th><th>Point (mm)</th><th>Normal</th><th>Model</th><th>μ</th></tr>");
        for (i, c) in l.contacts.iter().enumerate() {
            let body = match c.reaction_body {
                Some(r) => format!("{} (reaction on {})", body_name(l, c.body), body_name(l, r)),
                None => body_name(l, c.body),
            };
            let _ = write!(
                h,
                "<tr><td class=\"n\">{i}</td><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}{}</td><td class=\"n\">{}</td></tr>",
                esc(&c.source),
                esc(&body),
                mm3(&c.point),
                vec3(&c.normal),
                model_name(c.model),
                c.torsion.map(|t| format!(" (γ = {} mm)", mm(t))).unwrap_or_default(),
                num(c.mu)
            );
        }
        h.push_str("</table>");
    }
    section_close(h);
}

/// Locating (scheme, datum faces, clamp issues, feature errors), holding (clamp forces),
/// loading and machining access — the fixture designer's checks, as the layout records them.
fn locating_access(h: &mut String, l: &LayoutDoc) {
    section_open(h, "locating");
    match &l.locating {
        None => h.push_str("<p>No locating check: the layout has no elements.</p>"),
        Some(loc) => {
            let _ = write!(
                h,
                "<table><tr><th>Mode</th><td>{}</td></tr><tr><th>Deterministic</th><td>{}</td></tr><tr><th>Locator rank</th><td>{} of {}{}</td></tr><tr><th>Frictionless form closure</th><td>{}</td></tr><tr><th>Clamps over support</th><td>{}</td></tr><tr><th>Schemes</th><td>{}</td></tr></table>",
                esc(loc.mode.as_deref().unwrap_or("closure")),
                if loc.deterministic { "<span class=\"good\">yes</span>" } else { "<span class=\"warn\">no</span>" },
                loc.rank,
                loc.dimension,
                loc.condition.map(|c| format!(" (condition number {})", esc(&num(c)))).unwrap_or_default(),
                loc.form_closure.map_or("—", yes_no),
                loc.clamps_over_support.map_or("—", yes_no),
                esc(&loc.schemes.join("; "))
            );
            if !loc.locators.is_empty() {
                h.push_str("<h3>Datum faces</h3><table><tr><th>Contact</th><th>Source</th><th>Body</th><th>Face touched</th><th>Datum</th></tr>");
                for f in &loc.locators {
                    let _ = write!(
                        h,
                        "<tr><td class=\"n\">{}</td><td>{}</td><td class=\"n\">{}</td><td>{}</td><td>{}</td></tr>",
                        f.contact,
                        esc(&f.source),
                        f.body,
                        esc(&f.face),
                        esc(&f.datum)
                    );
                }
                h.push_str("</table>");
            }
            if !loc.clamp_issues.is_empty() {
                h.push_str("<h3>Clamp issues</h3><ul class=\"warnings\">");
                for c in &loc.clamp_issues {
                    let _ = write!(h, "<li>{}: {}</li>", esc(&c.clamp), esc(&c.reason));
                }
                h.push_str("</ul>");
            }
            if !loc.feature_errors.is_empty() {
                h.push_str("<h3>Locating accuracy</h3><p class=\"note\">Pose error from the locators' tolerances (Asada &amp; By, linear): worst case over the tolerance box and RMS with independent uniform errors, mm.</p><table><tr><th>Feature</th><th>Body</th><th>Worst, mm</th><th>RMS, mm</th><th>Tolerance, mm</th></tr>");
                for e in &loc.feature_errors {
                    let _ = write!(
                        h,
                        "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                        esc(&e.feature),
                        e.body,
                        esc(&num(e.worst_mm)),
                        if e.exact { "" } else { " (bound)" },
                        esc(&num(e.rms_mm)),
                        e.tolerance_mm.map(|t| esc(&num(t))).unwrap_or_else(|| "—".into())
                    );
                }
                h.push_str("</table>");
            }
        }
    }
    if let Some(c) = &l.clamping {
        let _ = write!(
            h,
            "<h3>Clamp forces</h3><p>Safety factor {} on the process loads; {}{}.</p><table><tr><th>Clamp</th><th>Set force, N</th><th>Rated, N</th><th>Utilization</th></tr>",
            esc(&num(c.safety_factor)),
            if c.feasible { "<span class=\"good\">every load is held within the ratings</span>".to_string() } else { format!("<span class=\"bad\">not held: {}</span>", esc(c.failure.as_deref().unwrap_or(""))) },
            c.governing.as_ref().map(|g| format!("; governing load: {}", esc(g))).unwrap_or_default()
        );
        for f in &c.forces {
            let _ = write!(
                h,
                "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                esc(&f.clamp),
                esc(&num(f.force_n)),
                esc(&num(f.rated_n)),
                esc(&num(f.utilization))
            );
        }
        h.push_str("</table>");
    }
    if let Some(ld) = &l.loading {
        let _ = write!(
            h,
            "<h3>Loading</h3><p>Along ({}, {}, {}) with the clamps released: {}. Order to put the parts in: {}.</p>",
            esc(&num(ld.direction[0])),
            esc(&num(ld.direction[1])),
            esc(&num(ld.direction[2])),
            if ld.clear { "<span class=\"good\">every part leaves freely</span>" } else { "<span class=\"bad\">blocked</span>" },
            esc(&ld.order.iter().map(|b| b.to_string()).collect::<Vec<_>>().join(", "))
        );
        if !ld.blocked.is_empty() {
            h.push_str("<ul class=\"warnings\">");
            for b in &ld.blocked {
                let _ = write!(h, "<li>{}</li>", esc(&b.reason));
            }
            h.push_str("</ul>");
        }
    }
    if let Some(a) = &l.access {
        let _ = write!(
            h,
            "<h3>Machining access</h3><p>{} keep-out volume(s) (shaded in the drawing); {} candidate(s) dropped for entering one.</p><table><tr><th>Operation</th><th>Body</th><th>Boxes</th></tr>",
            a.keepouts.len(),
            a.dropped
        );
        for k in &a.keepouts {
            let _ = write!(
                h,
                "<tr><td>{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
                esc(&k.name),
                k.body,
                esc(&k
                    .boxes
                    .iter()
                    .map(|b| format!(
                        "{} {}×{}×{} mm",
                        b.what,
                        num(2e3 * b.half[0]),
                        num(2e3 * b.half[1]),
                        num(2e3 * b.half[2])
                    ))
                    .collect::<Vec<_>>()
                    .join("; "))
            );
        }
        h.push_str("</table>");
    }
    section_close(h);
}

fn forces(h: &mut String, l: &LayoutDoc) {
    section_open(h, "forces");
    if l.force_targets.is_empty() {
        h.push_str("<p>No force targets: ");
        h.push_str(if l.status == LayoutStatus::Ok {
            "the job has no load cases.</p>"
        } else {
            "the layout is not in closure.</p>"
        });
        section_close(h);
        return;
    }
    let b = l.space.block_dim();
    let comps: &[&str] = if l.space == Space::Planar {
        &["fx", "fy", "τz/ℓ"]
    } else {
        &["fx", "fy", "fz", "τx/ℓ", "τy/ℓ", "τz/ℓ"]
    };
    h.push_str("<p class=\"note\">The external wrench of each load case per body, as in <code>layout.json</code>: forces in N and torques (about the body's torque reference) divided by its ℓ, so they are in N too. The element forces resist it (at most d of them non-zero, Thm 2.1.1).</p>");
    let rated: BTreeMap<&str, Option<f64>> = l
        .elements
        .iter()
        .map(|e| (e.id.as_str(), e.rated_force))
        .collect();
    for (k, ft) in l.force_targets.iter().enumerate() {
        let _ = write!(
            h,
            "<h3>Load case “{}”</h3><table><tr><th>Body</th>{}</tr>",
            esc(&ft.load),
            comps
                .iter()
                .map(|c| format!("<th>{c}</th>"))
                .collect::<String>()
        );
        for (j, chunk) in ft.wrench.chunks(b).enumerate() {
            let _ = write!(
                h,
                "<tr><td>{}</td>{}</tr>",
                esc(&body_name(l, j)),
                chunk
                    .iter()
                    .map(|v| format!("<td class=\"n\">{}</td>", num(*v)))
                    .collect::<String>()
            );
        }
        h.push_str("</table><table><tr><th>Element</th><th>Force (N)</th><th>Rated (N)</th><th>Utilization</th><th></th></tr>");
        for f in &ft.forces {
            let r = rated.get(f.element.as_str()).copied().flatten();
            let u = f.utilization;
            let bar = u
                .map(|u| {
                    format!(
                        "<span class=\"bar{}\" style=\"width:{}px\"></span>",
                        if u > 1.0 { " over" } else { "" },
                        coord((u.clamp(0.0, 1.5) * 120.0).max(1.0))
                    )
                })
                .unwrap_or_default();
            let _ = write!(
                h,
                "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{bar}</td></tr>",
                esc(&f.element),
                num(f.force),
                r.map(num).unwrap_or_else(|| "—".into()),
                u.map(|u| format!("{} %", num(100.0 * u))).unwrap_or_else(|| "—".into())
            );
        }
        let _ = write!(
            h,
            "</table><p>Largest utilization {} — {}</p>",
            fig(&format!("utilization-{k}"), ft.utilization, ""),
            if ft.feasible {
                "<span class=\"good\">every element within its rating</span>"
            } else {
                "<span class=\"bad\">NOT resisted within the ratings</span>"
            }
        );
    }
    section_close(h);
}

fn tradeoff(h: &mut String, l: &LayoutDoc) {
    section_open(h, "tradeoff");
    if l.tradeoff.is_empty() {
        h.push_str("<p id=\"tradeoff-none\">Trade-off curve not computed for this layout.</p>");
        section_close(h);
        return;
    }
    let mut pts: Vec<[f64; 2]> = l
        .tradeoff
        .iter()
        .map(|p| [p.elements as f64, p.quality])
        .collect();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let chosen = l.elements.len() as f64;
    let xr = plot::range_of(pts.iter().map(|p| p[0]).chain([chosen]));
    let yr = plot::range_of(pts.iter().map(|p| p[1]).chain([0.0]));
    let c = Chart::new(640.0, 320.0, (xr.0 - 0.5, xr.1 + 0.5), (yr.0, yr.1 * 1.1))
        .labels("number of elements", "quality ρ (MaxScale)");
    let mut s = c.open("tradeoff-chart", "Quality against number of elements");
    s.push_str(&c.line(&pts, "#0b5cad", 2.0));
    for p in &pts {
        let is_chosen = p[0] == chosen;
        s.push_str(&c.dot(
            *p,
            if is_chosen { 7.0 } else { 4.0 },
            if is_chosen { "#e06666" } else { "#0b5cad" },
            if is_chosen { "chosen" } else { "point" },
            &format!("{} elements: ρ = {}", p[0], num(p[1])),
        ));
        if is_chosen {
            s.push_str(&c.label(*p, 9.0, -9.0, "chosen"));
        }
    }
    s.push_str("</svg>");
    let _ = write!(
        h,
        "<figure>{s}<figcaption>Best quality found with each number of elements (MaxScale); the chosen layout ({} elements) in red.</figcaption></figure><table><tr><th>Elements</th><th>Quality</th></tr>",
        l.elements.len()
    );
    for p in &pts {
        let _ = write!(
            h,
            "<tr{}><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
            if p[0] == chosen {
                " class=\"chosen\""
            } else {
                ""
            },
            p[0],
            num(p[1])
        );
    }
    h.push_str("</table>");
    section_close(h);
}

fn wrench_space(h: &mut String, l: &LayoutDoc) {
    section_open(h, "wrench-space");
    if l.space != Space::Planar {
        let _ = write!(
            h,
            "<p>Not drawn: this is a spatial job, its wrench space has dimension {} (6 per body). Projections are drawn for planar jobs.</p>",
            6 * l.bodies.len()
        );
        section_close(h);
        return;
    }
    match wrench_panels(l) {
        Ok(s) => h.push_str(&s),
        Err(e) => {
            let _ = write!(h, "<p class=\"warn\">Not drawn: {}</p>", esc(&e));
        }
    }
    section_close(h);
}

fn wrench_panels(l: &LayoutDoc) -> std::result::Result<String, String> {
    let Some(w) = &l.wrench_space else {
        return Err("the layout records no wrench-space figure (written by an older clampwise, or no contacts)".into());
    };
    let q = l.quality.as_ref();
    let fm_name = q.map_or(ForceModelName::Sum, |q| q.force_model);
    let mut s = String::new();
    let _ = write!(
        s,
        "<p class=\"note\">The feasible wrench set P of the layout ({} force model, {} wrenches from {} contacts, torques divided by ℓ) projected onto coordinate planes, as in Fig. 2.2 of the thesis; the first view looks down the torque axis. Computed by the planner from the flat <code>contacts</code> and <code>bodies</code> of <code>layout.json</code>.</p>",
        force_model_name(fm_name),
        w.wrenches,
        w.contacts
    );
    if w.closure {
        let _ = write!(
            s,
            "<p>{} measure of the drawing: <span id=\"wrench-space-measure\" data-value=\"{}\">{}</span>{}{}.</p>",
            esc(&w.measure),
            exact(w.value),
            esc(&num(w.value)),
            match q {
                Some(q) if !w.fallback => format!(
                    " (layout quality: {}{})",
                    esc(&num(q.value)),
                    if (q.value - w.value).abs() <= 1e-6 * q.value.abs().max(1e-12) {
                        ", agrees"
                    } else {
                        ", DIFFERS"
                    }
                ),
                _ => String::new(),
            },
            if w.fallback {
                "; the layout's own measure needs the part boundary or the loads, so the nearest facet is that of the ball measure"
            } else {
                ""
            }
        );
    } else {
        s.push_str(
            "<p class=\"warn\">The origin is not inside P: no force closure, no nearest facet.</p>",
        );
    }
    if let Some(off) = w.facet_offset.filter(|_| w.closure) {
        let _ = write!(
            s,
            "<p>The nearest facet (red) is spanned by wrenches of <b>{}</b>; its distance from the origin is {}. The red dot is the foot of the perpendicular from the origin; the dashed circle is the largest ball's outline.</p>",
            esc(&w.facet_sources.join(", ")),
            esc(&num(off))
        );
    }
    let names = |a: &str| -> &'static str {
        match a {
            "fx" => "fx",
            "fy" => "fy",
            _ => "τz/ℓ",
        }
    };
    let bodies = l.bodies.len();
    for j in 0..bodies {
        if bodies > 1 {
            let _ = write!(s, "<h3>Body {}</h3>", esc(&body_name(l, j)));
        }
        s.push_str("<div class=\"panels\">");
        for p in l.projections.iter().filter(|p| p.body == j) {
            let ai = ["fx", "fy", "tz"]
                .iter()
                .position(|x| *x == p.axes[0])
                .unwrap_or(0);
            let bi = ["fx", "fy", "tz"]
                .iter()
                .position(|x| *x == p.axes[1])
                .unwrap_or(0);
            s.push_str(&projection_svg(
                &format!("wrench-{j}-{ai}-{bi}"),
                (names(&p.axes[0]), names(&p.axes[1])),
                &p.outline,
                &p.points,
                &p.facet,
                p.foot,
                p.radius,
            ));
        }
        s.push_str("</div>");
    }
    Ok(s)
}

fn projection_svg(
    id: &str,
    axes: (&str, &str),
    hull: &[[f64; 2]],
    points: &[[f64; 2]],
    facet: &[[f64; 2]],
    foot: Option<[f64; 2]>,
    radius: Option<f64>,
) -> String {
    let size = 320.0;
    let m = hull
        .iter()
        .chain(points)
        .flat_map(|p| [p[0].abs(), p[1].abs()])
        .fold(radius.unwrap_or(0.0), f64::max)
        .max(1e-9)
        * 1.12;
    let mut c = Chart::new(size, size, (-m, m), (-m, m)).labels(axes.0, axes.1);
    c.margin = [50.0, 10.0, 10.0, 40.0];
    c.width = size + c.margin[0] + c.margin[2] - c.margin[1] - c.margin[3];
    let mut s = c.open(id, &format!("projection onto ({}, {})", axes.0, axes.1));
    s.push_str(&c.line(&[[-m, 0.0], [m, 0.0]], "#999", 0.8));
    s.push_str(&c.line(&[[0.0, -m], [0.0, m]], "#999", 0.8));
    let poly = |pts: &[[f64; 2]]| -> String {
        pts.iter()
            .map(|p| format!("{},{}", coord(c.px(p[0])), coord(c.py(p[1]))))
            .collect::<Vec<_>>()
            .join(" ")
    };
    if hull.len() >= 3 {
        let _ = write!(
            s,
            "<polygon class=\"hull\" points=\"{}\" fill=\"#6d9eeb\" fill-opacity=\"0.25\" stroke=\"#0b3d91\" stroke-width=\"1.4\"/>",
            poly(hull)
        );
    }
    if let Some(r) = radius {
        let _ = write!(
            s,
            "<ellipse cx=\"{}\" cy=\"{}\" rx=\"{}\" ry=\"{}\" fill=\"none\" stroke=\"#1a7f37\" stroke-width=\"1.2\" stroke-dasharray=\"4 3\"/>",
            coord(c.px(0.0)),
            coord(c.py(0.0)),
            coord(c.px(r) - c.px(0.0)),
            coord(c.py(0.0) - c.py(r))
        );
    }
    if facet.len() >= 2 {
        let _ = write!(
            s,
            "<polygon class=\"facet\" points=\"{}\" fill=\"#e06666\" fill-opacity=\"0.45\" stroke=\"#b42318\" stroke-width=\"1.6\"/>",
            poly(facet)
        );
    }
    for p in points {
        let _ = write!(
            s,
            "<circle cx=\"{}\" cy=\"{}\" r=\"2.2\" fill=\"#0b3d91\"/>",
            coord(c.px(p[0])),
            coord(c.py(p[1]))
        );
    }
    if let Some(f) = foot {
        s.push_str(&c.dot(
            f,
            4.0,
            "#b42318",
            "foot",
            "nearest point of the facet's plane",
        ));
    }
    s.push_str(&c.dot([0.0, 0.0], 2.5, "#111", "origin", "origin"));
    s.push_str("</svg>");
    s
}

fn gripper(h: &mut String, l: &LayoutDoc) {
    section_open(h, "gripper");
    match &l.gripper {
        None => h.push_str("<p id=\"no-gripper\">No gripper in this job.</p>"),
        Some(g) => gripper_section(h, g),
    }
    section_close(h);
}

fn gripper_section(h: &mut String, g: &GripperResult) {
    let _ = write!(
        h,
        "<table class=\"kv\"><tr><th>Program</th><td><code id=\"gripper-program\">{}</code></td></tr><tr><th>Part</th><td>{}</td></tr><tr><th>Final orientation</th><td>{} <span class=\"note\">(jaws, counter-clockwise from the part's +x axis)</span></td></tr><tr><th>Final opening</th><td>{} mm</td></tr><tr><th>Start orientation, direction</th><td>{}°, {}</td></tr><tr><th>Transitions</th><td>{}</td></tr></table>",
        esc(&g.program),
        esc(&g.part),
        fig("gripper-final", g.final_orientation_deg, "°"),
        mm(g.width),
        num(g.theta0_deg),
        esc(&g.direction),
        g.transitions
    );
    // The diameter function with its valleys.
    if g.diameter.is_empty() {
        h.push_str("<p>The diameter function was not sampled.</p>");
    } else {
        let dmm: Vec<[f64; 2]> = g.diameter.iter().map(|p| [p[0], p[1] * 1000.0]).collect();
        let yr = plot::range_of(dmm.iter().map(|p| p[1]));
        let pad = 0.1 * (yr.1 - yr.0).max(1e-6);
        let c = Chart::new(640.0, 300.0, (0.0, 180.0), (yr.0 - pad, yr.1 + pad))
            .labels("jaw orientation θ (°)", "diameter d(θ) (mm)");
        let mut s = c.open("diameter-chart", "Diameter function");
        if let Some([lo, hi]) = g.valley_deg {
            let (lo, hi) = (lo.rem_euclid(180.0), hi.rem_euclid(180.0));
            if lo <= hi {
                s.push_str(&c.band(lo, hi, "#f5c542", "valley"));
            } else {
                s.push_str(&c.band(lo, 180.0, "#f5c542", "valley"));
                s.push_str(&c.band(0.0, hi, "#f5c542", "valley"));
            }
        }
        s.push_str(&c.line(&dmm, "#0b5cad", 1.8));
        for m in &g.minima {
            s.push_str(&c.dot(
                [m[0].rem_euclid(180.0), m[1] * 1000.0],
                4.5,
                "#1a7f37",
                "minimum",
                &format!("minimum {}° {} mm", num(m[0]), mm(m[1])),
            ));
        }
        for m in &g.maxima {
            s.push_str(&c.dot(
                [m[0].rem_euclid(180.0), m[1] * 1000.0],
                4.5,
                "#b42318",
                "maximum",
                &format!("maximum {}° {} mm", num(m[0]), mm(m[1])),
            ));
        }
        let f = g.final_orientation_deg.rem_euclid(180.0);
        s.push_str(&c.line(&[[f, c.y.0], [f, c.y.1]], "#111", 1.2));
        s.push_str(&c.label([f, c.y.1], 4.0, 12.0, "final"));
        s.push_str("</svg>");
        let _ = write!(
            h,
            "<figure>{s}<figcaption>d(θ) over [0°, 180°): minima green, maxima red, the valley the acquisition ends in shaded{}; the black line is the final orientation.</figcaption></figure>",
            g.valley_deg
                .map(|v| format!(" ({}° … {}°)", num(v[0]), num(v[1])))
                .unwrap_or_default()
        );
    }
    // The simulated acquisition.
    if g.trace.is_empty() {
        h.push_str("<p>No trace of the simulated acquisition.</p>");
        return;
    }
    let n = g.trace.len();
    let ori: Vec<[f64; 2]> = g
        .trace
        .iter()
        .enumerate()
        .map(|(i, r)| [i as f64, r.orientation_deg])
        .collect();
    let wid: Vec<[f64; 2]> = g
        .trace
        .iter()
        .enumerate()
        .map(|(i, r)| [i as f64, r.width * 1000.0])
        .collect();
    let xr = (0.0, (n.max(2) - 1) as f64);
    for (id, title, ylab, pts, color) in [
        (
            "trace-orientation",
            "Jaw orientation per transition",
            "orientation (°)",
            &ori,
            "#0b5cad",
        ),
        (
            "trace-width",
            "Jaw opening per transition",
            "opening (mm)",
            &wid,
            "#8a4b08",
        ),
    ] {
        let yr = plot::range_of(pts.iter().map(|p| p[1]));
        let c = Chart::new(640.0, 220.0, xr, yr).labels("transition", ylab);
        let mut s = c.open(id, title);
        s.push_str(&c.line(pts, color, 1.6));
        for p in pts.iter() {
            s.push_str(&format!(
                "<circle cx=\"{}\" cy=\"{}\" r=\"2\" fill=\"{color}\"/>",
                coord(c.px(p[0])),
                coord(c.py(p[1]))
            ));
        }
        s.push_str("</svg>");
        let _ = write!(
            h,
            "<figure>{s}<figcaption>{}</figcaption></figure>",
            esc(title)
        );
    }
    // The final orientation as a small diagram: the part's +x axis and the jaws.
    let a = g.final_orientation_deg.to_radians();
    let (cx, cy, r) = (90.0, 90.0, 70.0);
    let (ux, uy) = (a.cos(), -a.sin());
    let (nx, ny) = (-uy, ux);
    let jaw = |sgn: f64| {
        format!(
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#b42318\" stroke-width=\"5\"/>",
            coord(cx + sgn * 0.55 * r * nx - 0.45 * r * ux),
            coord(cy + sgn * 0.55 * r * ny - 0.45 * r * uy),
            coord(cx + sgn * 0.55 * r * nx + 0.45 * r * ux),
            coord(cy + sgn * 0.55 * r * ny + 0.45 * r * uy)
        )
    };
    let _ = write!(
        h,
        "<figure><svg class=\"chart\" id=\"gripper-final-orientation\" viewBox=\"0 0 180 180\" width=\"180\" height=\"180\" role=\"img\"><title>Final jaw orientation</title><circle cx=\"90\" cy=\"90\" r=\"70\" fill=\"none\" stroke=\"#ccc\"/><line x1=\"90\" y1=\"90\" x2=\"170\" y2=\"90\" stroke=\"#555\" stroke-dasharray=\"3 2\"/><text x=\"150\" y=\"84\" font-size=\"11\">+x</text>{}{}</svg><figcaption>Final orientation {}°: the jaws (red) close across the part; dashed, the part's +x axis.</figcaption></figure>",
        jaw(1.0),
        jaw(-1.0),
        num(g.final_orientation_deg)
    );
    h.push_str("<details><summary>Trace rows</summary><table><tr><th>#</th><th>X (mm)</th><th>Y (mm)</th><th>Orientation (°)</th><th>Opening (mm)</th><th>State</th></tr>");
    for (i, r) in g.trace.iter().enumerate() {
        let _ = write!(
            h,
            "<tr><td class=\"n\">{i}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
            mm(r.x),
            mm(r.y),
            num(r.orientation_deg),
            mm(r.width),
            r.state
        );
    }
    h.push_str("</table></details>");
}

fn assumptions(h: &mut String, l: &LayoutDoc) {
    section_open(h, "assumptions");
    let mut models: BTreeMap<String, usize> = BTreeMap::new();
    for c in &l.contacts {
        let k = match c.model {
            ModelName::Frictionless => "frictionless".to_string(),
            m => format!("{} μ = {}", model_name(m), num(c.mu)),
        };
        *models.entry(k).or_default() += 1;
    }
    let models_s: Vec<String> = models.iter().map(|(k, n)| format!("{n} × {k}")).collect();
    h.push_str("<table class=\"kv\">");
    let _ = write!(
        h,
        "<tr><th>Friction model</th><td>{}</td></tr>",
        esc(&if models_s.is_empty() {
            "no contacts".to_string()
        } else {
            models_s.join(", ")
        })
    );
    if let Some(q) = &l.quality {
        let _ = write!(
            h,
            "<tr><th>Cone discretization</th><td>{} unit-magnitude forces per cone (§2.1.3){}; loss factor {}</td></tr><tr><th>Force model</th><td>{} — {}</td></tr><tr><th>Measure</th><td>{} ({})</td></tr>",
            q.cone_points,
            if l.space == Space::Planar { " on the arc" } else { " per ring, plus the normal" },
            fig("loss-factor", q.loss_factor, ""),
            force_model_name(q.force_model),
            match q.force_model {
                ForceModelName::Sum => "all contact forces together at most 1 (χ_con)",
                ForceModelName::Max => "each contact's force at most 1 (χ_max)",
                ForceModelName::Groups => "the forces of each element (and of the table) together at most 1 (χ_hyb)",
            },
            esc(q.measure.name()),
            esc(&q.method)
        );
    }
    let _ = write!(
        h,
        "<tr><th>Seed</th><td><span id=\"seed\" data-value=\"{}\">{}</span></td></tr><tr><th>Tool</th><td>{} {}</td></tr><tr><th>Units</th><td>job in {}, layout.json in metres and radians</td></tr><tr><th>Table</th><td>{}: pitch {} mm, bore Ø{} mm, {} × {} bores ({})</td></tr>",
        l.seed,
        l.seed,
        esc(&l.tool.name),
        esc(&l.tool.version),
        esc(l.job_units.as_deref().unwrap_or("?")),
        esc(&l.table.kit),
        mm(l.table.pitch),
        mm(l.table.bore_diameter),
        l.table.extent[0],
        l.table.extent[1],
        esc(&l.table.pattern)
    );
    if let Some(m) = &l.mechanics {
        let _ = write!(
            h,
            "<tr><th>Mechanics</th><td>gravity {}, density {} kg/m³</td></tr>",
            if m.gravity { "on" } else { "off" },
            num(m.density)
        );
    }
    h.push_str("</table><h3>Torque reference and characteristic length per body</h3><table><tr><th>Body</th><th>Torque reference (mm)</th><th>ℓ (mm)</th></tr>");
    for (i, b) in l.bodies.iter().enumerate() {
        let _ = write!(
            h,
            "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\" id=\"ell-{i}\" data-value=\"{}\">{}</td></tr>",
            esc(&b.id),
            mm3(&b.torque_reference),
            exact(b.characteristic_length),
            mm(b.characteristic_length)
        );
    }
    h.push_str("</table><h3>Inputs</h3><table><tr><th>File (from the job)</th><th>From the layout</th><th>SHA-256 (at planning)</th></tr>");
    for c in &l.inputs {
        let _ = write!(
            h,
            "<tr><td><code>{}</code></td><td><code>{}</code></td><td><code>{}</code></td></tr>",
            esc(&c.path),
            esc(c.from_layout.as_deref().unwrap_or("—")),
            esc(&c.sha256)
        );
    }
    h.push_str("</table>");
    let outs: Vec<String> = l
        .outputs
        .iter()
        .map(|o| format!("<code>{}</code>", esc(o)))
        .collect();
    let _ = write!(
        h,
        "<p class=\"note\">Outputs written with this layout: {}. Format {} ({}).</p>",
        if outs.is_empty() {
            "—".into()
        } else {
            outs.join(", ")
        },
        esc(&l.format),
        if l.format == LAYOUT_FORMAT {
            "this build's"
        } else {
            "not this build's"
        }
    );
    section_close(h);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::doc::layout::{GripperTraceRow, TradeoffPoint};

    /// A small spatial layout: one block on the table, a pin and a clamp.
    const SAMPLE: &str = r#"{
      "format": "clampwise.layout/1", "status": "ok", "job": "block",
      "tool": {"name": "clampwise", "version": "0.1.0"}, "seed": 1, "space": "spatial",
      "job_units": "mm",
      "inputs": [{"path": "block.stl", "sha256": "3375f25bce84402eb4df0114bcadd1ee491216a7f1114d0e0f63aaaaaaaaaaaa"}],
      "kit": "k",
      "table": {"kit": "k", "pitch": 0.05, "bore_diameter": 0.016, "extent": [4, 4],
                "pattern": "grid", "origin": [0.0, 0.0, 0.0]},
      "parts": [{"id": "block", "source": "block.stl", "bodies": [0],
                 "pose": {"xyz": [0.05, 0.05, 0.0], "rpy": [0.0, 0.0, 0.0]}}],
      "bodies": [{"id": "block", "part": "block", "torque_reference": [0.07, 0.07, 0.01],
                  "characteristic_length": 0.03}],
      "elements": [
        {"id": "E1", "kind": "locator-pin", "kit_entry": "pin", "bore": [0, 1],
         "position": [0.0, 0.05, 0.0], "orientation_deg": 0.0, "rated_force": 5000.0,
         "cost": 1.0, "contacts": [{"body": 0, "point": [0.05, 0.06, 0.01], "normal": [1.0, 0.0, 0.0]}]},
        {"id": "E2", "kind": "side-clamp", "kit_entry": "clamp", "bore": [3, 1],
         "position": [0.15, 0.05, 0.0], "orientation_deg": 180.0, "rated_force": 2000.0,
         "cost": 3.0, "contacts": [{"body": 0, "point": [0.09, 0.06, 0.01], "normal": [-1.0, 0.0, 0.0]}]}],
      "contacts": [
        {"body": 0, "point": [0.05, 0.06, 0.01], "normal": [1.0, 0.0, 0.0], "model": "frictionless", "mu": 0.0, "source": "E1"},
        {"body": 0, "point": [0.09, 0.06, 0.01], "normal": [-1.0, 0.0, 0.0], "model": "frictionless", "mu": 0.0, "source": "E2"}],
      "quality": {"measure": "ball", "force_model": "sum", "value": 0.1, "lower": 0.1, "upper": 0.1,
                  "exact": true, "method": "expanding-polytope", "loss_factor": 1.0, "cone_points": 8},
      "bill": [{"kit_entry": "clamp", "count": 1, "description": "clamp"},
               {"kit_entry": "pin", "count": 1, "description": "pin"}]
    }"#;

    fn sample() -> LayoutDoc {
        LayoutDoc::parse_only(SAMPLE, Path::new("layout.json")).expect("sample layout")
    }

    #[test]
    fn budget_is_the_smallest_rating() {
        let l = sample();
        let (f, id) = force_budget(&l).expect("rated elements");
        let min = l
            .elements
            .iter()
            .filter_map(|e| e.rated_force)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(f, min);
        assert!(l.elements.iter().any(|e| e.id == id));
        let loads = headline_loads(&l, 0.5, f);
        assert_eq!(loads[0].0, 0.5 * f);
        assert_eq!(loads[0].1, 0.5 * f * l.bodies[0].characteristic_length);
    }

    #[test]
    fn names_are_escaped_and_output_is_stable() {
        let mut l = sample();
        l.job = "<script>alert(1)</script> & co".into();
        l.bodies[0].id = "a\"b'<c>".into();
        let a = render(&l).expect("render");
        let b = render(&l).expect("render");
        assert_eq!(a, b);
        assert!(!a.contains("<script"));
        assert!(a.contains("&lt;script&gt;alert(1)&lt;/script&gt; &amp; co"));
        assert!(a.contains("a&quot;b&#39;&lt;c&gt;"));
        for id in SECTION_IDS {
            assert!(a.contains(&format!("<section id=\"{id}\">")), "{id}");
        }
        // The drawing is made from the layout; no file beside it is read.
        assert!(a.contains("drawn from <code>layout.json</code>"));
        assert!(a.contains("records no inspection figures"));
        assert!(a.contains("No gripper in this job"));
    }

    #[test]
    fn gripper_and_tradeoff_are_drawn_when_present() {
        let mut l = sample();
        l.tradeoff = vec![
            TradeoffPoint {
                elements: 2,
                quality: 0.01,
            },
            TradeoffPoint {
                elements: 3,
                quality: 0.12,
            },
            TradeoffPoint {
                elements: 4,
                quality: 0.15,
            },
        ];
        l.gripper = Some(GripperResult {
            program: "program.ngc".into(),
            part: "bracket".into(),
            final_orientation_deg: 90.0,
            width: 0.05,
            theta0_deg: 10.0,
            direction: "ccw".into(),
            transitions: 2,
            diameter: (0..180)
                .map(|t| [t as f64, 0.05 + 0.03 * (t as f64).to_radians().sin().abs()])
                .collect(),
            minima: vec![[0.0, 0.05]],
            maxima: vec![[90.0, 0.08]],
            valley_deg: Some([150.0, 30.0]),
            trace: vec![
                GripperTraceRow {
                    x: 0.1,
                    y: 0.2,
                    orientation_deg: 10.0,
                    width: 0.08,
                    state: 0,
                },
                GripperTraceRow {
                    x: 0.1,
                    y: 0.2,
                    orientation_deg: 0.0,
                    width: 0.05,
                    state: 8,
                },
            ],
        });
        let a = render(&l).expect("render");
        assert!(a.contains("id=\"tradeoff-chart\""));
        assert_eq!(
            a.matches("class=\"chosen\"").count(),
            2,
            "dot and table row"
        );
        assert!(a.contains("id=\"diameter-chart\""));
        assert_eq!(
            a.matches("class=\"valley\"").count(),
            2,
            "a wrapped valley is two bands"
        );
        assert!(a.contains("id=\"trace-orientation\""));
        assert!(a.contains("program.ngc"));
    }

    #[test]
    fn inline_svg_rejects_active_content() {
        assert!(inline_svg("<?xml version=\"1.0\"?>\n<svg><circle/></svg>\n").is_some());
        assert!(inline_svg("<svg><script>x</script></svg>").is_none());
        assert!(inline_svg("<svg onload=\"x\"></svg>").is_none());
        assert!(inline_svg("<svg><a href=\"https://e.com\">x</a></svg>").is_none());
        assert!(inline_svg("<svg><path marker-end=\"url(#arrow)\"/></svg>").is_some());
        assert!(inline_svg("no drawing").is_none());
    }
}
