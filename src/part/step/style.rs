//! Colours of solids from the file's presentation styles (the parse tree; truck reads none).
//!
//! The chain followed: `STYLED_ITEM` / `OVER_RIDING_STYLED_ITEM` (usually listed by a
//! `MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION` or a `DRAUGHTING_MODEL`, but
//! found wherever it is) → `PRESENTATION_STYLE_ASSIGNMENT` (or `…_BY_CONTEXT`) →
//! `SURFACE_STYLE_USAGE` → `SURFACE_SIDE_STYLE` → `SURFACE_STYLE_FILL_AREA` →
//! `FILL_AREA_STYLE` → `FILL_AREA_STYLE_COLOUR` → `COLOUR_RGB` or
//! `DRAUGHTING_PRE_DEFINED_COLOUR`; a `SURFACE_STYLE_RENDERING` side style gives its surface
//! colour when there is no fill area. Curve and point styles are not surface colours and
//! are skipped. An over-riding styled item wins over a plain one on the same item.
//!
//! A body has **one** colour: the style of its solid, else of its (outer) shell, else the
//! colour most of its faces carry (ties: the colour of the first such face in the shell's
//! order). Per-face colours are reduced to that one; colours given to a `MAPPED_ITEM` or
//! to an assembly occurrence (`CONTEXT_DEPENDENT_OVER_RIDING_STYLED_ITEM`) are not read.

use std::collections::{BTreeMap, HashMap};

use ruststep::ast::Parameter;

use super::graph::{as_real, as_ref, as_refs, as_str, params, Graph};
use super::tree::Solid;

/// An RGB colour, each component in 0..=1 as the file gives it.
pub(crate) type Rgb = [f64; 3];

/// The surface colour of every styled item of the file.
pub(crate) struct Styles {
    /// Item id → (colour, from an over-riding styled item).
    by_item: HashMap<u64, (Rgb, bool)>,
    /// Things the user should know (a colour that could not be read).
    pub warnings: Vec<String>,
}

/// `DRAUGHTING_PRE_DEFINED_COLOUR` names (ISO 10303-46 / AP214) and their RGB values.
fn predefined(name: &str) -> Option<Rgb> {
    Some(match name.trim().to_ascii_lowercase().as_str() {
        "red" => [1.0, 0.0, 0.0],
        "green" => [0.0, 1.0, 0.0],
        "blue" => [0.0, 0.0, 1.0],
        "yellow" => [1.0, 1.0, 0.0],
        "magenta" => [1.0, 0.0, 1.0],
        "cyan" => [0.0, 1.0, 1.0],
        "black" => [0.0, 0.0, 0.0],
        "white" => [1.0, 1.0, 1.0],
        _ => return None,
    })
}

/// The styles list and the styled item of a (possibly complex) styled-item record: the
/// first list parameter, and the first reference after it (a complex entity writes the
/// name in its `REPRESENTATION_ITEM` record, so positions vary).
fn styled(p: &[Parameter]) -> Option<(Vec<u64>, u64)> {
    let at = p.iter().position(|q| matches!(q, Parameter::List(_)))?;
    let item = p[at + 1..].iter().find_map(as_ref)?;
    Some((as_refs(&p[at]), item))
}

impl Styles {
    /// Reads every styled item of `g`.
    pub fn read(g: &Graph) -> Styles {
        let mut s = Styles {
            by_item: HashMap::new(),
            warnings: Vec::new(),
        };
        for (name, overriding) in [("STYLED_ITEM", false), ("OVER_RIDING_STYLED_ITEM", true)] {
            for &id in g.ids(name) {
                let Some((styles, item)) = g.part(id, name).and_then(styled) else {
                    continue;
                };
                let overriding = overriding || g.part(id, "OVER_RIDING_STYLED_ITEM").is_some();
                let Some(c) = styles.iter().find_map(|&a| s.assignment(g, a)) else {
                    continue;
                };
                match s.by_item.get(&item) {
                    Some((_, true)) => {}
                    Some((_, false)) if !overriding => {}
                    _ => {
                        s.by_item.insert(item, (c, overriding));
                    }
                }
            }
        }
        s
    }

    /// The surface colour of a presentation style assignment.
    fn assignment(&mut self, g: &Graph, a: u64) -> Option<Rgb> {
        let p = g
            .part(a, "PRESENTATION_STYLE_ASSIGNMENT")
            .or_else(|| g.part(a, "PRESENTATION_STYLE_BY_CONTEXT"))?;
        let styles = p.first().map(as_refs).unwrap_or_default();
        styles.into_iter().find_map(|u| {
            let usage = g.part(u, "SURFACE_STYLE_USAGE")?;
            let side = usage.get(1).and_then(as_ref)?;
            self.side_style(g, side)
        })
    }

    fn side_style(&mut self, g: &Graph, side: u64) -> Option<Rgb> {
        let p = g.part(side, "SURFACE_SIDE_STYLE")?;
        let elements = p
            .iter()
            .find(|q| matches!(q, Parameter::List(_)))
            .map(as_refs)
            .unwrap_or_default();
        let fill = elements.iter().find_map(|&e| {
            let fa = g
                .part(e, "SURFACE_STYLE_FILL_AREA")?
                .first()
                .and_then(as_ref)?;
            let fas = g.part(fa, "FILL_AREA_STYLE")?;
            let colours = fas
                .iter()
                .find(|q| matches!(q, Parameter::List(_)))
                .map(as_refs)
                .unwrap_or_default();
            colours.into_iter().find_map(|fc| {
                let c = g
                    .part(fc, "FILL_AREA_STYLE_COLOUR")?
                    .iter()
                    .find_map(as_ref)?;
                self.colour(g, c)
            })
        });
        fill.or_else(|| {
            elements.iter().find_map(|&e| {
                let r = g.part(e, "SURFACE_STYLE_RENDERING")?;
                let c = r.iter().find_map(as_ref)?;
                self.colour(g, c)
            })
        })
    }

    /// A `COLOUR_RGB` (the last three numbers of its record) or a pre-defined colour; a
    /// component outside 0..=1 or not finite makes the colour unreadable (a warning).
    fn colour(&mut self, g: &Graph, c: u64) -> Option<Rgb> {
        if let Some(p) = g.part(c, "COLOUR_RGB") {
            let nums: Vec<f64> = p.iter().filter_map(as_real).collect();
            if nums.len() >= 3 {
                let rgb = [
                    nums[nums.len() - 3],
                    nums[nums.len() - 2],
                    nums[nums.len() - 1],
                ];
                if rgb.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)) {
                    return Some(rgb);
                }
            }
            self.warnings.push(format!(
                "{}: {} is not three components in 0..1: the colour is ignored",
                g.file.display(),
                g.place(c)
            ));
            return None;
        }
        if let Some(p) = g.part(c, "DRAUGHTING_PRE_DEFINED_COLOUR") {
            let name = p.iter().find_map(as_str).unwrap_or("");
            if let Some(rgb) = predefined(name) {
                return Some(rgb);
            }
            self.warnings.push(format!(
                "{}: {} names the unknown colour '{name}': the colour is ignored",
                g.file.display(),
                g.place(c)
            ));
        }
        None
    }

    /// The colour of one item, when it is styled.
    pub fn of(&self, item: u64) -> Option<Rgb> {
        self.by_item.get(&item).map(|(c, _)| *c)
    }

    /// The one colour of a solid (rule in the module documentation).
    pub fn of_solid(&self, g: &Graph, solid: &Solid) -> Option<Rgb> {
        if self.by_item.is_empty() {
            return None;
        }
        if let Some(c) = self.of(solid.id) {
            return Some(c);
        }
        if let Some(c) = solid.shells.iter().find_map(|(s, _)| self.of(*s)) {
            return Some(c);
        }
        // Face colours: the most frequent, the first seen on a tie.
        let mut counts: BTreeMap<[u64; 3], (usize, usize, Rgb)> = BTreeMap::new();
        let mut order = 0;
        for (shell, _) in &solid.shells {
            let faces = g
                .records(*shell)
                .first()
                .map(params)
                .and_then(|p| p.iter().find(|q| matches!(q, Parameter::List(_))))
                .map(as_refs)
                .unwrap_or_default();
            for f in faces {
                if let Some(c) = self.of(f) {
                    let e = counts.entry(c.map(f64::to_bits)).or_insert((0, order, c));
                    e.0 += 1;
                    order += 1;
                }
            }
        }
        counts
            .into_values()
            .min_by_key(|(n, first, _)| (std::cmp::Reverse(*n), *first))
            .map(|(_, _, c)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn file(data: &str) -> String {
        format!("ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\nFILE_NAME('a','',(''),(''),'','','');\nFILE_SCHEMA(('AUTOMOTIVE_DESIGN'));\nENDSEC;\nDATA;\n{data}ENDSEC;\nEND-ISO-10303-21;\n")
    }

    const CHAIN: &str = "#2=SURFACE_STYLE_USAGE(.BOTH.,#3);\n#3=SURFACE_SIDE_STYLE('',(#4));\n#4=SURFACE_STYLE_FILL_AREA(#5);\n#5=FILL_AREA_STYLE('',(#6));\n#6=FILL_AREA_STYLE_COLOUR('',#7);\n";

    #[test]
    fn rgb_and_predefined_colours_and_overrides() {
        let text = file(&format!(
            "#1=PRESENTATION_STYLE_ASSIGNMENT((#2));\n{CHAIN}#7=COLOUR_RGB('',0.25,0.5,1.);\n\
             #11=PRESENTATION_STYLE_ASSIGNMENT((#12));\n#12=SURFACE_STYLE_USAGE(.BOTH.,#13);\n#13=SURFACE_SIDE_STYLE('',(#14));\n#14=SURFACE_STYLE_FILL_AREA(#15);\n#15=FILL_AREA_STYLE('',(#16));\n#16=FILL_AREA_STYLE_COLOUR('',#17);\n#17=DRAUGHTING_PRE_DEFINED_COLOUR('green');\n\
             #20=STYLED_ITEM('',(#1),#30);\n#21=OVER_RIDING_STYLED_ITEM('',(#11),#31,#20);\n#22=STYLED_ITEM('',(#1),#31);\n\
             #30=CARTESIAN_POINT('',(0.,0.,0.));\n#31=CARTESIAN_POINT('',(0.,0.,1.));\n"
        ));
        let g = Graph::parse(Path::new("t.step"), &text).unwrap();
        let s = Styles::read(&g);
        assert_eq!(s.of(30), Some([0.25, 0.5, 1.0]));
        assert_eq!(
            s.of(31),
            Some([0.0, 1.0, 0.0]),
            "the over-riding style wins"
        );
        assert!(s.warnings.is_empty());
    }

    #[test]
    fn out_of_range_colour_is_ignored_with_a_warning() {
        let text = file(&format!(
            "#1=PRESENTATION_STYLE_ASSIGNMENT((#2));\n{CHAIN}#7=COLOUR_RGB('',1.5,0.,0.);\n#20=STYLED_ITEM('',(#1),#30);\n#30=CARTESIAN_POINT('',(0.,0.,0.));\n"
        ));
        let g = Graph::parse(Path::new("t.step"), &text).unwrap();
        let s = Styles::read(&g);
        assert_eq!(s.of(30), None);
        assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
        assert!(s.warnings[0].contains("#7 COLOUR_RGB"), "{:?}", s.warnings);
    }

    #[test]
    fn face_colours_reduce_to_the_most_frequent() {
        let solid = Solid {
            id: 40,
            shells: vec![(41, true)],
            metres: 1e-3,
        };
        let text = file(&format!(
            "#1=PRESENTATION_STYLE_ASSIGNMENT((#2));\n{CHAIN}#7=COLOUR_RGB('',1.,0.,0.);\n\
             #11=PRESENTATION_STYLE_ASSIGNMENT((#12));\n#12=SURFACE_STYLE_USAGE(.BOTH.,#13);\n#13=SURFACE_SIDE_STYLE('',(#14));\n#14=SURFACE_STYLE_FILL_AREA(#15);\n#15=FILL_AREA_STYLE('',(#16));\n#16=FILL_AREA_STYLE_COLOUR('',#17);\n#17=COLOUR_RGB('',0.,0.,1.);\n\
             #20=STYLED_ITEM('',(#11),#50);\n#21=STYLED_ITEM('',(#1),#51);\n#22=STYLED_ITEM('',(#1),#52);\n\
             #40=MANIFOLD_SOLID_BREP('',#41);\n#41=CLOSED_SHELL('',(#50,#51,#52));\n\
             #50=CARTESIAN_POINT('',(0.,0.,0.));\n#51=CARTESIAN_POINT('',(0.,0.,1.));\n#52=CARTESIAN_POINT('',(0.,0.,2.));\n"
        ));
        let g = Graph::parse(Path::new("t.step"), &text).unwrap();
        let s = Styles::read(&g);
        assert_eq!(s.of_solid(&g, &solid), Some([1.0, 0.0, 0.0]));
    }
}
