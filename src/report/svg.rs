//! The to-scale top view of a layout (`layout.svg`): lattice bores (used ones highlighted),
//! part outlines, elements with labels, contact normals as arrows, a scale bar and a title
//! block. One drawing unit is one millimetre (`width="…mm"` with a matching `viewBox`), so
//! the drawing prints at 1:1; the view is cropped to the parts and elements plus a margin.
//!
//! The writer takes plain data ([`SvgLayout`]) so it can be fed from a layout document.
//! Output is deterministic: input order, numbers printed by [`fmt_mm`], no dates.

use std::fmt::Write as _;

use crate::doc::layout::{ElementSolid, LayoutDoc};

/// A bore to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct SvgBore {
    /// Centre (metres, table frame).
    pub position: [f64; 2],
    /// Is an element standing in it?
    pub used: bool,
    /// Label for used bores (e.g. the index `3,4`).
    pub label: String,
}

/// A part outline: closed loops (metres, table frame).
#[derive(Debug, Clone, PartialEq)]
pub struct SvgOutline {
    /// Part name.
    pub name: String,
    /// Closed loops of the outline.
    pub loops: Vec<Vec<[f64; 2]>>,
    /// Fill colour (RGB, 0..1) from the part file; `None`: the drawing's part colour.
    pub color: Option<[f64; 3]>,
}

/// A footprint shape of an element (metres, table frame).
#[derive(Debug, Clone, PartialEq)]
pub enum SvgShape {
    /// A circle.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
    /// A closed polygon (e.g. a rotated box).
    Polygon(Vec<[f64; 2]>),
}

/// An element to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct SvgElement {
    /// Label (kit entry id and bore).
    pub label: String,
    /// Kind name (`locator-pin`, `side-clamp`, ...): clamps are drawn in red, locators blue.
    pub kind: String,
    /// Footprint.
    pub shapes: Vec<SvgShape>,
    /// Where the label goes.
    pub anchor: [f64; 2],
}

/// A contact normal (metres, table frame): point and inward unit normal (its in-plane part
/// is drawn; a vertical normal is drawn as a dot).
#[derive(Debug, Clone, PartialEq)]
pub struct SvgArrow {
    /// Contact point.
    pub point: [f64; 2],
    /// In-plane components of the inward normal.
    pub normal: [f64; 2],
    /// A clamp's push (drawn as an arrow); otherwise a locator (the drafting triangle).
    pub clamp: bool,
}

/// Everything the top view shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SvgLayout {
    /// Drawing title (job name).
    pub title: String,
    /// Lines of the title block (`("Kit", "system16-metric")`, ...).
    pub info: Vec<(String, String)>,
    /// Plate corners (metres).
    pub plate: ([f64; 2], [f64; 2]),
    /// Bore pitch (metres): sets the margin around the view.
    pub pitch: f64,
    /// Bore radius (metres).
    pub bore_radius: f64,
    /// Bores.
    pub bores: Vec<SvgBore>,
    /// Part outlines.
    pub outlines: Vec<SvgOutline>,
    /// Elements.
    pub elements: Vec<SvgElement>,
    /// Contact normals.
    pub arrows: Vec<SvgArrow>,
    /// Machining keep-outs seen from above (polygons, metres), shaded.
    pub keepouts: Vec<Vec<[f64; 2]>>,
}

/// A length in millimetres with at most 3 decimals, trailing zeros dropped, no `-0`.
pub fn fmt_mm(v: f64) -> String {
    if !v.is_finite() {
        return "0".into();
    }
    let s = format!("{:.3}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

struct View {
    lo: [f64; 2],
    hi: [f64; 2],
    pad: f64,
}

impl View {
    /// Table-frame metres → drawing millimetres (y down).
    fn x(&self, x: f64) -> f64 {
        (x - self.lo[0]) * 1000.0 + self.pad
    }
    fn y(&self, y: f64) -> f64 {
        (self.hi[1] - y) * 1000.0 + self.pad
    }
    fn w(&self) -> f64 {
        (self.hi[0] - self.lo[0]) * 1000.0 + 2.0 * self.pad
    }
    fn h(&self) -> f64 {
        (self.hi[1] - self.lo[1]) * 1000.0 + 2.0 * self.pad
    }
}

fn extend(b: &mut Option<([f64; 2], [f64; 2])>, p: [f64; 2]) {
    match b {
        None => *b = Some((p, p)),
        Some((lo, hi)) => {
            lo[0] = lo[0].min(p[0]);
            lo[1] = lo[1].min(p[1]);
            hi[0] = hi[0].max(p[0]);
            hi[1] = hi[1].max(p[1]);
        }
    }
}

/// A "nice" scale-bar length (1, 2 or 5 × 10^k mm) near a quarter of `width_mm`.
fn scale_bar_length(width_mm: f64) -> f64 {
    let target = (width_mm / 4.0).max(1e-3);
    let k = target.log10().floor();
    let base = 10f64.powf(k);
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * base)
        .find(|&l| l <= target)
        .unwrap_or(base)
}

/// Writes the top view as SVG text.
pub fn write_svg(l: &SvgLayout) -> String {
    // The region of interest: parts and elements, grown by 1.5 pitches, within the plate.
    let mut b: Option<([f64; 2], [f64; 2])> = None;
    for o in &l.outlines {
        for lp in &o.loops {
            for p in lp {
                extend(&mut b, *p);
            }
        }
    }
    for e in &l.elements {
        for s in &e.shapes {
            match s {
                SvgShape::Circle { center, radius } => {
                    extend(&mut b, [center[0] - radius, center[1] - radius]);
                    extend(&mut b, [center[0] + radius, center[1] + radius]);
                }
                SvgShape::Polygon(ps) => ps.iter().for_each(|p| extend(&mut b, *p)),
            }
        }
    }
    let (plo, phi) = l.plate;
    let grow = 1.5 * l.pitch.max(0.0);
    let (lo, hi) = match b {
        Some((lo, hi)) => (
            [(lo[0] - grow).max(plo[0]), (lo[1] - grow).max(plo[1])],
            [(hi[0] + grow).min(phi[0]), (hi[1] + grow).min(phi[1])],
        ),
        None => (plo, phi),
    };
    let (lo, hi) = if hi[0] > lo[0] && hi[1] > lo[1] {
        (lo, hi)
    } else {
        (plo, phi)
    };
    let span = ((hi[0] - lo[0]).max(hi[1] - lo[1]) * 1000.0).max(1.0);
    let font = (span / 60.0).clamp(2.0, 12.0);
    let view = View {
        lo,
        hi,
        pad: 4.0 * font,
    };
    let title_h = font * (2.5 + 1.4 * l.info.len() as f64);
    let (w, h) = (view.w(), view.h() + title_h);
    let stroke = font / 10.0;
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}mm\" height=\"{}mm\" viewBox=\"0 0 {} {}\" font-family=\"sans-serif\" font-size=\"{}\">",
        fmt_mm(w), fmt_mm(h), fmt_mm(w), fmt_mm(h), fmt_mm(font)
    );
    let _ = writeln!(s, "<title>{}</title>", esc(&l.title));
    let _ = writeln!(
        s,
        "<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"10\" refY=\"5\" markerWidth=\"6\" markerHeight=\"6\" orient=\"auto-start-reverse\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"#1a7f37\"/></marker></defs>"
    );
    let _ = writeln!(
        s,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>",
        fmt_mm(w),
        fmt_mm(h)
    );
    // plate (clipped to the view)
    let (cx0, cy1) = (plo[0].max(lo[0]), phi[1].min(hi[1]));
    let (cx1, cy0) = (phi[0].min(hi[0]), plo[1].max(lo[1]));
    let _ = writeln!(
        s,
        "<g id=\"plate\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#eef0f3\" stroke=\"#888\" stroke-width=\"{}\"/></g>",
        fmt_mm(view.x(cx0)),
        fmt_mm(view.y(cy1)),
        fmt_mm((cx1 - cx0) * 1000.0),
        fmt_mm((cy1 - cy0) * 1000.0),
        fmt_mm(stroke)
    );
    // bores
    let _ = writeln!(s, "<g id=\"bores\">");
    let inside = |p: &[f64; 2]| p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1];
    for bo in l.bores.iter().filter(|b| inside(&b.position)) {
        let (fill, sw) = if bo.used {
            ("#f5c542", stroke * 2.0)
        } else {
            ("none", stroke)
        };
        let _ = writeln!(
            s,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{fill}\" stroke=\"#555\" stroke-width=\"{}\"/>",
            fmt_mm(view.x(bo.position[0])),
            fmt_mm(view.y(bo.position[1])),
            fmt_mm(l.bore_radius * 1000.0),
            fmt_mm(sw)
        );
    }
    let _ = writeln!(s, "</g>");
    // parts
    let _ = writeln!(s, "<g id=\"parts\" fill=\"#f0c08a\" fill-opacity=\"0.6\" stroke=\"#8a4b08\" stroke-width=\"{}\" fill-rule=\"evenodd\">", fmt_mm(stroke * 2.0));
    for o in &l.outlines {
        let mut d = String::new();
        for lp in &o.loops {
            for (k, p) in lp.iter().enumerate() {
                let _ = write!(
                    d,
                    "{}{},{} ",
                    if k == 0 { "M" } else { "L" },
                    fmt_mm(view.x(p[0])),
                    fmt_mm(view.y(p[1]))
                );
            }
            d.push_str("Z ");
        }
        let fill = o
            .color
            .map(|c| format!(" fill=\"{}\"", crate::doc::layout::hex_color(&c)))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "<path d=\"{}\"{fill}><title>{}</title></path>",
            d.trim_end(),
            esc(&o.name)
        );
    }
    let _ = writeln!(s, "</g>");
    // elements
    let _ = writeln!(
        s,
        "<g id=\"elements\" stroke-width=\"{}\">",
        fmt_mm(stroke * 1.5)
    );
    for e in &l.elements {
        let (fill, line) = if e.kind.contains("clamp") {
            ("#e06666", "#7a1010")
        } else {
            ("#6d9eeb", "#0b3d91")
        };
        let _ = writeln!(
            s,
            "<g fill=\"{fill}\" fill-opacity=\"0.8\" stroke=\"{line}\"><title>{} ({})</title>",
            esc(&e.label),
            esc(&e.kind)
        );
        for sh in &e.shapes {
            match sh {
                SvgShape::Circle { center, radius } => {
                    let _ = writeln!(
                        s,
                        "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"/>",
                        fmt_mm(view.x(center[0])),
                        fmt_mm(view.y(center[1])),
                        fmt_mm(radius * 1000.0)
                    );
                }
                SvgShape::Polygon(ps) => {
                    let pts: Vec<String> = ps
                        .iter()
                        .map(|p| format!("{},{}", fmt_mm(view.x(p[0])), fmt_mm(view.y(p[1]))))
                        .collect();
                    let _ = writeln!(s, "<polygon points=\"{}\"/>", pts.join(" "));
                }
            }
        }
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" fill=\"#111\" stroke=\"none\">{}</text>",
            fmt_mm(view.x(e.anchor[0]) + font * 0.6),
            fmt_mm(view.y(e.anchor[1]) - font * 0.6),
            esc(&e.label)
        );
        let _ = writeln!(s, "</g>");
    }
    let _ = writeln!(s, "</g>");
    // machining keep-outs
    if !l.keepouts.is_empty() {
        let _ = writeln!(
            s,
            "<g id=\"keepouts\" fill=\"#b42318\" fill-opacity=\"0.15\" stroke=\"#b42318\" stroke-dasharray=\"4 2\" stroke-width=\"{}\">",
            fmt_mm(stroke)
        );
        for k in &l.keepouts {
            let pts: Vec<String> = k
                .iter()
                .map(|p| format!("{},{}", fmt_mm(view.x(p[0])), fmt_mm(view.y(p[1]))))
                .collect();
            let _ = writeln!(s, "<polygon points=\"{}\"/>", pts.join(" "));
        }
        let _ = writeln!(s, "</g>");
    }
    // contact normals
    let len = 2.5 * font;
    let _ = writeln!(
        s,
        "<g id=\"contacts\" stroke=\"#1a7f37\" fill=\"#1a7f37\" stroke-width=\"{}\">",
        fmt_mm(stroke * 1.5)
    );
    for a in l.arrows.iter().filter(|a| !a.clamp) {
        // Locator: the drafting triangle, its apex on the contact, pointing along the
        // inward normal (a dot-in-triangle for a support from below).
        let (x, y) = (view.x(a.point[0]), view.y(a.point[1]));
        let n = (a.normal[0].hypot(a.normal[1])).max(0.0);
        let (ux, uy) = if n < 1e-6 {
            (0.0, -1.0)
        } else {
            (a.normal[0] / n, -a.normal[1] / n)
        };
        let (px, py) = (-uy, ux);
        let (h, w) = (1.4 * font, 0.8 * font);
        let _ = writeln!(
            s,
            "<path class=\"locator\" d=\"M{} {} L{} {} L{} {} Z\" fill=\"none\"/>",
            fmt_mm(x),
            fmt_mm(y),
            fmt_mm(x - ux * h + px * w),
            fmt_mm(y - uy * h + py * w),
            fmt_mm(x - ux * h - px * w),
            fmt_mm(y - uy * h - py * w)
        );
    }
    for a in l.arrows.iter().filter(|a| a.clamp) {
        let (x, y) = (view.x(a.point[0]), view.y(a.point[1]));
        let n = (a.normal[0].hypot(a.normal[1])).max(0.0);
        if n < 1e-6 {
            let _ = writeln!(
                s,
                "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"/>",
                fmt_mm(x),
                fmt_mm(y),
                fmt_mm(font * 0.3)
            );
        } else {
            let (ux, uy) = (a.normal[0] / n, -a.normal[1] / n);
            let _ = writeln!(
                s,
                "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" marker-end=\"url(#arrow)\"/>",
                fmt_mm(x - ux * len),
                fmt_mm(y - uy * len),
                fmt_mm(x),
                fmt_mm(y)
            );
        }
    }
    let _ = writeln!(s, "</g>");
    // scale bar
    let bar = scale_bar_length(view.w() - 2.0 * view.pad);
    let (bx, by) = (view.pad, view.h() - view.pad * 0.5);
    let _ = writeln!(
        s,
        "<g id=\"scale-bar\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#111\"/><text x=\"{}\" y=\"{}\">{} mm</text></g>",
        fmt_mm(bx),
        fmt_mm(by - font * 0.4),
        fmt_mm(bar),
        fmt_mm(font * 0.4),
        fmt_mm(bx + bar + font * 0.5),
        fmt_mm(by),
        fmt_mm(bar)
    );
    // title block
    let ty = view.h();
    let _ = writeln!(
        s,
        "<g id=\"title-block\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#111\" stroke-width=\"{}\"/>",
        fmt_mm(stroke),
        fmt_mm(ty),
        fmt_mm(w - 2.0 * stroke),
        fmt_mm(title_h - stroke),
        fmt_mm(stroke * 2.0)
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" font-size=\"{}\" font-weight=\"bold\">{}</text>",
        fmt_mm(font),
        fmt_mm(ty + font * 1.6),
        fmt_mm(font * 1.3),
        esc(&l.title)
    );
    for (k, (key, val)) in l.info.iter().enumerate() {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\">{}: {}</text>",
            fmt_mm(font),
            fmt_mm(ty + font * (3.0 + 1.4 * k as f64)),
            esc(key),
            esc(val)
        );
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(s, "</svg>");
    s
}

/// Writes the top view to `path` through a temporary file renamed when complete.
pub fn write_svg_file(layout: &SvgLayout, path: &std::path::Path) -> crate::Result<()> {
    crate::doc::common::write_atomic(path, &write_svg(layout))
}

/// The top-view drawing of a layout document: the table's bores (used ones marked), the
/// bodies' outlines, the elements' footprints (their solids seen from above) with labels,
/// and the element contacts' normals. `info` is the title block's rows.
pub fn svg_from_layout(l: &LayoutDoc, info: Vec<(String, String)>) -> SvgLayout {
    use super::usd::element_pose;
    use nalgebra::Point3;
    let t = &l.table;
    let used: Vec<String> = l
        .elements
        .iter()
        .map(|e| {
            e.bore_label
                .clone()
                .unwrap_or_else(|| format!("{},{}", e.bore[0], e.bore[1]))
        })
        .collect();
    let bores = t
        .bores
        .iter()
        .map(|b| SvgBore {
            position: b.position,
            used: used.contains(&b.label),
            label: b.label.clone(),
        })
        .collect();
    let outlines = l
        .bodies
        .iter()
        .map(|b| SvgOutline {
            name: b.id.clone(),
            loops: b.outline.clone(),
            color: b.color,
        })
        .collect();
    let mut elements = Vec::new();
    let mut arrows = Vec::new();
    for (e, label) in l.elements.iter().zip(&used) {
        let pose = element_pose(&e.position, e.orientation_deg);
        let shapes = e
            .solids
            .iter()
            .map(|s| match *s {
                ElementSolid::Cylinder { radius, center, .. } => {
                    let q = pose * Point3::new(center[0], center[1], 0.0);
                    SvgShape::Circle {
                        center: [q.x, q.y],
                        radius,
                    }
                }
                ElementSolid::Box { size, center } => SvgShape::Polygon(
                    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                        .iter()
                        .map(|(sx, sy)| {
                            let q = pose
                                * Point3::new(
                                    center[0] + sx * 0.5 * size[0],
                                    center[1] + sy * 0.5 * size[1],
                                    0.0,
                                );
                            [q.x, q.y]
                        })
                        .collect(),
                ),
            })
            .collect();
        elements.push(SvgElement {
            label: format!("{} @{}", e.kit_entry, label),
            kind: e.kind.clone(),
            shapes,
            anchor: [e.position[0], e.position[1]],
        });
        for c in &e.contacts {
            arrows.push(SvgArrow {
                point: [c.point[0], c.point[1]],
                normal: [c.normal[0], c.normal[1]],
                clamp: e.kind.ends_with("-clamp"),
            });
        }
    }
    let margin = 0.5 * t.pitch;
    let plate = t.plate.map_or_else(
        || {
            let o = t.origin;
            (
                [o[0] - margin, o[1] - margin],
                [
                    o[0] + (t.extent[0].max(1) - 1) as f64 * t.pitch + margin,
                    o[1] + (t.extent[1].max(1) - 1) as f64 * t.pitch + margin,
                ],
            )
        },
        |p| (p[0], p[1]),
    );
    SvgLayout {
        title: format!("{} — {}", l.job, l.kit),
        info,
        plate,
        pitch: t.pitch,
        bore_radius: 0.5 * t.bore_diameter,
        bores,
        outlines,
        elements,
        arrows,
        keepouts: l
            .access
            .iter()
            .flat_map(|a| a.keepouts.iter())
            .map(|k| k.footprint.clone())
            .collect(),
    }
}

/// The title block of a layout's drawing: status, quality, elements, seed.
pub fn layout_info(l: &LayoutDoc) -> Vec<(String, String)> {
    let (name, q) = l
        .quality
        .as_ref()
        .map_or(("quality", 0.0), |q| (q.measure.name(), q.value));
    vec![
        (
            "status".to_string(),
            format!("{:?}", l.status).to_lowercase(),
        ),
        ("quality".to_string(), format!("{name} = {q:.6}")),
        ("elements".to_string(), l.elements.len().to_string()),
        ("seed".to_string(), l.seed.to_string()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn millimetres_print_the_same_way() {
        assert_eq!(fmt_mm(12.0), "12");
        assert_eq!(fmt_mm(-0.0001), "0");
        assert_eq!(fmt_mm(0.1 + 0.2), "0.3");
        assert_eq!(fmt_mm(1.23456), "1.235");
    }

    #[test]
    fn scale_bar_is_nice() {
        assert_eq!(scale_bar_length(400.0), 100.0);
        assert_eq!(scale_bar_length(100.0), 20.0);
        assert_eq!(scale_bar_length(30.0), 5.0);
    }

    #[test]
    fn drawing_is_to_scale_and_escaped() {
        let l = SvgLayout {
            title: "job <1>".into(),
            info: vec![("Kit".into(), "k".into())],
            plate: ([-0.025, -0.025], [0.175, 0.125]),
            pitch: 0.05,
            bore_radius: 0.008,
            bores: vec![SvgBore {
                position: [0.0, 0.0],
                used: true,
                label: "0,0".into(),
            }],
            outlines: vec![],
            elements: vec![],
            arrows: vec![],
            keepouts: vec![],
        };
        let s = write_svg(&l);
        assert!(s.contains("job &lt;1&gt;"));
        // no parts or elements: the view is the plate, 200 mm wide plus padding
        assert!(s.contains("r=\"8\""), "bore radius 8 mm");
        assert!(s.contains("width=\"200\""), "{s}");
    }
}
