//! Products, assemblies, placements and units, resolved from the entity graph (truck-stepio
//! gives bare shells; everything here comes from the parse tree).
//!
//! - A product's shape: `PRODUCT_DEFINITION` ← `PRODUCT_DEFINITION_SHAPE` ←
//!   `SHAPE_DEFINITION_REPRESENTATION` → a representation, plus the representations tied
//!   to it by a plain `SHAPE_REPRESENTATION_RELATIONSHIP`.
//! - An assembly's components: `NEXT_ASSEMBLY_USAGE_OCCURRENCE` (parent, child), placed by
//!   the `CONTEXT_DEPENDENT_SHAPE_REPRESENTATION` of that occurrence, whose
//!   `ITEM_DEFINED_TRANSFORMATION` maps the child's placement onto the parent's.
//! - `MAPPED_ITEM`s inside a representation place another representation.
//! - Units: the length unit of each representation's `GLOBAL_UNIT_ASSIGNED_CONTEXT`
//!   (`SI_UNIT` with any prefix, or a `CONVERSION_BASED_UNIT` such as the inch).

use std::collections::{BTreeMap, BTreeSet, HashMap};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::graph::{as_enum, as_real, as_reals, as_ref, as_refs, as_str, Graph};
use super::{ProductNode, StepUnit};
use crate::Result;

/// Deepest assembly nesting followed (a cycle in a broken file stops here with an error).
pub const MAX_ASSEMBLY_DEPTH: usize = 64;

/// A solid of the file: its entity and the shells that bound it.
#[derive(Debug, Clone)]
pub(crate) struct Solid {
    /// The `MANIFOLD_SOLID_BREP` (or `BREP_WITH_VOIDS`, `FACETED_BREP`,
    /// `SHELL_BASED_SURFACE_MODEL`, bare shell) entity.
    pub id: u64,
    /// Shell entities with their sense (`false` for a void, whose faces point inwards).
    pub shells: Vec<(u64, bool)>,
    /// Metres per unit of the representation the solid belongs to.
    pub metres: f64,
}

/// One placed instance of a solid.
#[derive(Debug, Clone)]
pub(crate) struct Placed {
    /// Instance path below the root (`l-bracket-assembly_1/nut_3`), or the product name.
    pub name: String,
    /// The product the solid belongs to.
    pub product: String,
    /// The solid.
    pub solid: Solid,
    /// Its pose in the file's root frame (metres).
    pub pose: Isometry3<f64>,
}

/// What the walk found.
pub(crate) struct Structure {
    pub placed: Vec<Placed>,
    pub roots: Vec<ProductNode>,
    pub units: Vec<StepUnit>,
    pub warnings: Vec<String>,
}

struct Index {
    /// PRODUCT_DEFINITION or NAUO → representations (via PDS and SDR).
    shapes: HashMap<u64, Vec<u64>>,
    /// Representation → representations tied by a plain SHAPE_REPRESENTATION_RELATIONSHIP.
    links: HashMap<u64, Vec<u64>>,
    /// PRODUCT_DEFINITION → NAUOs whose parent it is (file order).
    children: BTreeMap<u64, Vec<u64>>,
    /// PRODUCT_DEFINITION used as a child somewhere.
    is_child: BTreeSet<u64>,
    /// NAUO → representation relationship with its transformation (via PDS and CDSR).
    placements: HashMap<u64, u64>,
}

const SOLID_TYPES: &[&str] = &[
    "MANIFOLD_SOLID_BREP",
    "BREP_WITH_VOIDS",
    "FACETED_BREP",
    "SHELL_BASED_SURFACE_MODEL",
];

fn si_prefix(p: &str) -> Option<f64> {
    Some(match p {
        "EXA" => 1e18,
        "PETA" => 1e15,
        "TERA" => 1e12,
        "GIGA" => 1e9,
        "MEGA" => 1e6,
        "KILO" => 1e3,
        "HECTO" => 1e2,
        "DECA" => 1e1,
        "DECI" => 1e-1,
        "CENTI" => 1e-2,
        "MILLI" => 1e-3,
        "MICRO" => 1e-6,
        "NANO" => 1e-9,
        "PICO" => 1e-12,
        "FEMTO" => 1e-15,
        "ATTO" => 1e-18,
        _ => return None,
    })
}

fn si_symbol(p: &str) -> &'static str {
    match p {
        "KILO" => "km",
        "HECTO" => "hm",
        "DECA" => "dam",
        "DECI" => "dm",
        "CENTI" => "cm",
        "MILLI" => "mm",
        "MICRO" => "µm",
        "NANO" => "nm",
        _ => "m",
    }
}

pub(crate) struct Resolver<'g> {
    g: &'g Graph,
    idx: Index,
    unit_cache: std::cell::RefCell<HashMap<u64, StepUnit>>,
    warnings: std::cell::RefCell<Vec<String>>,
}

impl<'g> Resolver<'g> {
    pub fn new(g: &'g Graph) -> Resolver<'g> {
        let mut idx = Index {
            shapes: HashMap::new(),
            links: HashMap::new(),
            children: BTreeMap::new(),
            is_child: BTreeSet::new(),
            placements: HashMap::new(),
        };
        // PDS → its definition (PD or NAUO).
        let mut pds_def = HashMap::new();
        for &id in g.ids("PRODUCT_DEFINITION_SHAPE") {
            if let Some(def) = g
                .part(id, "PRODUCT_DEFINITION_SHAPE")
                .and_then(|p| p.get(2))
                .and_then(as_ref)
            {
                pds_def.insert(id, def);
            }
        }
        for &id in g.ids("SHAPE_DEFINITION_REPRESENTATION") {
            let Some(p) = g.part(id, "SHAPE_DEFINITION_REPRESENTATION") else {
                continue;
            };
            if let (Some(pds), Some(rep)) = (p.first().and_then(as_ref), p.get(1).and_then(as_ref))
            {
                if let Some(def) = pds_def.get(&pds) {
                    idx.shapes.entry(*def).or_default().push(rep);
                }
            }
        }
        for &id in g.ids("SHAPE_REPRESENTATION_RELATIONSHIP") {
            // Only the plain relationship: with a transformation it places a component.
            if g.records(id).len() != 1 {
                continue;
            }
            let p = g
                .part(id, "SHAPE_REPRESENTATION_RELATIONSHIP")
                .unwrap_or(&[]);
            if let (Some(a), Some(b)) = (p.get(2).and_then(as_ref), p.get(3).and_then(as_ref)) {
                idx.links.entry(a).or_default().push(b);
                idx.links.entry(b).or_default().push(a);
            }
        }
        for &id in g.ids("NEXT_ASSEMBLY_USAGE_OCCURRENCE") {
            let p = g.part(id, "NEXT_ASSEMBLY_USAGE_OCCURRENCE").unwrap_or(&[]);
            if let (Some(parent), Some(child)) =
                (p.get(3).and_then(as_ref), p.get(4).and_then(as_ref))
            {
                idx.children.entry(parent).or_default().push(id);
                idx.is_child.insert(child);
            }
        }
        for &id in g.ids("CONTEXT_DEPENDENT_SHAPE_REPRESENTATION") {
            let p = g
                .part(id, "CONTEXT_DEPENDENT_SHAPE_REPRESENTATION")
                .unwrap_or(&[]);
            if let (Some(rr), Some(pds)) = (p.first().and_then(as_ref), p.get(1).and_then(as_ref)) {
                if let Some(nauo) = pds_def.get(&pds) {
                    idx.placements.insert(*nauo, rr);
                }
            }
        }
        Resolver {
            g,
            idx,
            unit_cache: Default::default(),
            warnings: Default::default(),
        }
    }

    /// Walks every root product; falls back to every solid of the file when no product
    /// places one.
    pub fn structure(self) -> Result<Structure> {
        let g = self.g;
        let mut placed = Vec::new();
        let mut roots = Vec::new();
        let pds: Vec<u64> = g.ids("PRODUCT_DEFINITION").to_vec();
        for pd in pds {
            if self.idx.is_child.contains(&pd) {
                continue;
            }
            let name = self.product_name(pd);
            let mut stack = vec![pd];
            if let Some(node) =
                self.walk(pd, Isometry3::identity(), &name, &mut stack, &mut placed)?
            {
                roots.push(node);
            }
        }
        let reached: BTreeSet<u64> = placed.iter().map(|p| p.solid.id).collect();
        let all = self.all_solids();
        if placed.is_empty() {
            for id in all {
                let metres = self.unit_of_item(id)?;
                let shells = self.shells(id)?;
                let name = self.item_name(id).unwrap_or_else(|| format!("solid #{id}"));
                roots.push(ProductNode {
                    name: name.clone(),
                    product: name.clone(),
                    bodies: vec![placed.len()],
                    children: Vec::new(),
                });
                placed.push(Placed {
                    name: name.clone(),
                    product: name,
                    solid: Solid { id, shells, metres },
                    pose: Isometry3::identity(),
                });
            }
        } else {
            let unplaced: Vec<String> = all
                .iter()
                .filter(|id| !reached.contains(id))
                .map(|id| format!("#{id}"))
                .collect();
            if !unplaced.is_empty() {
                self.warnings.borrow_mut().push(format!(
                    "{}: {} solid(s) not placed by any product were ignored: {}",
                    g.file.display(),
                    unplaced.len(),
                    unplaced.join(", ")
                ));
            }
        }
        let mut units: Vec<StepUnit> = self.unit_cache.borrow().values().cloned().collect();
        units.sort_by(|a, b| a.name.cmp(&b.name));
        units.dedup();
        let warnings = self.warnings.into_inner();
        Ok(Structure {
            placed,
            roots,
            units,
            warnings,
        })
    }

    fn all_solids(&self) -> Vec<u64> {
        let mut ids: BTreeSet<u64> = SOLID_TYPES
            .iter()
            .flat_map(|t| self.g.ids(t).iter().copied())
            .collect();
        // Solids inside a BREP_WITH_VOIDS are parts of it, not solids of their own.
        if ids.is_empty() {
            ids.extend(self.g.ids("CLOSED_SHELL").iter().copied());
        }
        ids.into_iter().collect()
    }

    fn product_name(&self, pd: u64) -> String {
        let g = self.g;
        let formation = g
            .records(pd)
            .first()
            .and_then(|r| super::graph::params(r).get(2))
            .and_then(as_ref);
        let product = formation.and_then(|f| {
            g.records(f)
                .first()
                .and_then(|r| super::graph::params(r).get(2))
                .and_then(as_ref)
        });
        product
            .and_then(|p| {
                let prm = g.part(p, "PRODUCT")?;
                let name = prm.get(1).and_then(as_str).filter(|s| !s.trim().is_empty());
                let id = prm
                    .first()
                    .and_then(as_str)
                    .filter(|s| !s.trim().is_empty());
                name.or(id).map(|s| s.trim().to_string())
            })
            .unwrap_or_else(|| format!("product #{pd}"))
    }

    fn item_name(&self, id: u64) -> Option<String> {
        self.g
            .records(id)
            .first()
            .and_then(|r| super::graph::params(r).first().and_then(as_str))
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
    }

    /// The representations of a product definition, closed over plain relationships.
    fn reps_of(&self, pd: u64) -> Vec<u64> {
        let mut seen = BTreeSet::new();
        let mut todo: Vec<u64> = self.idx.shapes.get(&pd).cloned().unwrap_or_default();
        let mut out = Vec::new();
        while let Some(r) = todo.pop() {
            if seen.insert(r) {
                out.push(r);
                if let Some(l) = self.idx.links.get(&r) {
                    todo.extend(l.iter().copied());
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// (items, context) of a representation entity.
    fn rep(&self, id: u64) -> Option<(Vec<u64>, u64)> {
        let g = self.g;
        let recs = g.records(id);
        let p = if recs.len() == 1 && recs[0].name.ends_with("REPRESENTATION") {
            super::graph::params(&recs[0])
        } else {
            g.part(id, "REPRESENTATION")?
        };
        Some((
            p.get(1).map(as_refs).unwrap_or_default(),
            p.get(2).and_then(as_ref)?,
        ))
    }

    fn walk(
        &self,
        pd: u64,
        pose: Isometry3<f64>,
        name: &str,
        stack: &mut Vec<u64>,
        placed: &mut Vec<Placed>,
    ) -> Result<Option<ProductNode>> {
        let g = self.g;
        if stack.len() > MAX_ASSEMBLY_DEPTH {
            return Err(g
                .error(pd, format!("assembly nesting deeper than {MAX_ASSEMBLY_DEPTH} levels (a product contains itself?)"))
                .with_hint("the assembly structure is cyclic: export it again"));
        }
        let product = self.product_name(pd);
        let mut node = ProductNode {
            name: name.to_string(),
            product: product.clone(),
            bodies: Vec::new(),
            children: Vec::new(),
        };
        let mut seen_solids = BTreeSet::new();
        let mut seen_reps = BTreeSet::new();
        for rep in self.reps_of(pd) {
            let mut found = Vec::new();
            self.collect(rep, pose, &mut seen_reps, &mut found, 0)?;
            for (solid, solid_pose) in found {
                if !seen_solids.insert((solid.id, pose_key(&solid_pose))) {
                    continue;
                }
                node.bodies.push(placed.len());
                placed.push(Placed {
                    name: name.to_string(),
                    product: product.clone(),
                    solid,
                    pose: solid_pose,
                });
            }
        }
        for &nauo in self.idx.children.get(&pd).map(Vec::as_slice).unwrap_or(&[]) {
            let p = g
                .part(nauo, "NEXT_ASSEMBLY_USAGE_OCCURRENCE")
                .unwrap_or(&[]);
            let Some(child) = p.get(4).and_then(as_ref) else {
                continue;
            };
            if stack.contains(&child) {
                return Err(g
                    .error(nauo, "the assembly contains itself")
                    .with_hint("the assembly structure is cyclic: export it again"));
            }
            let inst = p
                .get(1)
                .and_then(as_str)
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .unwrap_or_else(|| self.product_name(child));
            let local = self.occurrence_pose(nauo, pd, child)?;
            let path = if stack.len() == 1 {
                inst
            } else {
                format!("{name}/{inst}")
            };
            stack.push(child);
            let sub = self.walk(child, pose * local, &path, stack, placed)?;
            stack.pop();
            if let Some(mut sub) = sub {
                sub.name = path.rsplit('/').next().unwrap_or(&path).to_string();
                node.children.push(sub);
            }
        }
        if node.bodies.is_empty() && node.children.is_empty() {
            return Ok(None);
        }
        Ok(Some(node))
    }

    /// Solids reachable from representation `rep` (items, mapped items), with poses.
    fn collect(
        &self,
        rep: u64,
        pose: Isometry3<f64>,
        seen: &mut BTreeSet<u64>,
        out: &mut Vec<(Solid, Isometry3<f64>)>,
        depth: usize,
    ) -> Result<()> {
        let g = self.g;
        if depth > MAX_ASSEMBLY_DEPTH {
            return Err(g.error(
                rep,
                "mapped items nested too deeply (a representation maps itself?)",
            ));
        }
        if !seen.insert(rep) {
            return Ok(());
        }
        let Some((items, ctx)) = self.rep(rep) else {
            return Ok(());
        };
        let metres = self.length_unit(ctx, rep)?.metres;
        for item in items {
            if SOLID_TYPES.iter().any(|t| g.part(item, t).is_some()) {
                let shells = self.shells(item)?;
                out.push((
                    Solid {
                        id: item,
                        shells,
                        metres,
                    },
                    pose,
                ));
            } else if let Some(p) = g.part(item, "MAPPED_ITEM") {
                let (Some(map), Some(target)) =
                    (p.get(1).and_then(as_ref), p.get(2).and_then(as_ref))
                else {
                    return Err(g.error(
                        item,
                        "a MAPPED_ITEM needs a REPRESENTATION_MAP and a target placement",
                    ));
                };
                let mp = g.part(map, "REPRESENTATION_MAP").ok_or_else(|| {
                    g.error(
                        item,
                        format!("its mapping source #{map} is not a REPRESENTATION_MAP"),
                    )
                })?;
                let (Some(origin), Some(mapped)) =
                    (mp.first().and_then(as_ref), mp.get(1).and_then(as_ref))
                else {
                    return Err(g.error(
                        map,
                        "a REPRESENTATION_MAP needs an origin and a representation",
                    ));
                };
                let mapped_metres = match self.rep(mapped) {
                    Some((_, c)) => self.length_unit(c, mapped)?.metres,
                    None => metres,
                };
                let t = self.placement(target, metres)?
                    * self.placement(origin, mapped_metres)?.inverse();
                // A mapped representation may be placed several times: its own `seen`.
                let mut sub_seen = BTreeSet::new();
                self.collect(mapped, pose * t, &mut sub_seen, out, depth + 1)?;
            }
        }
        Ok(())
    }

    /// The shells of a solid item.
    fn shells(&self, item: u64) -> Result<Vec<(u64, bool)>> {
        let g = self.g;
        let oriented = |s: u64| -> (u64, bool) {
            if let Some(p) = g.part(s, "ORIENTED_CLOSED_SHELL") {
                let el = p.iter().filter_map(as_ref).next_back().unwrap_or(s);
                let sense = p.iter().rev().find_map(|q| match q {
                    ruststep::ast::Parameter::Enumeration(e) => Some(e == "T"),
                    _ => None,
                });
                (el, sense.unwrap_or(true))
            } else {
                (s, true)
            }
        };
        let out = if let Some(p) = g.part(item, "BREP_WITH_VOIDS") {
            let outer = g
                .part(item, "MANIFOLD_SOLID_BREP")
                .and_then(|q| q.get(1).and_then(as_ref))
                .or_else(|| p.get(1).and_then(as_ref));
            let mut v: Vec<(u64, bool)> = outer.into_iter().map(|o| (o, true)).collect();
            let voids = p
                .iter()
                .rev()
                .find(|q| !as_refs(q).is_empty())
                .map(as_refs)
                .unwrap_or_default();
            v.extend(voids.into_iter().map(oriented));
            v
        } else if let Some(p) = g
            .part(item, "MANIFOLD_SOLID_BREP")
            .or_else(|| g.part(item, "FACETED_BREP"))
        {
            p.get(1)
                .and_then(as_ref)
                .map(|o| vec![oriented(o)])
                .unwrap_or_default()
        } else if let Some(p) = g.part(item, "SHELL_BASED_SURFACE_MODEL") {
            p.get(1)
                .map(as_refs)
                .unwrap_or_default()
                .into_iter()
                .map(oriented)
                .collect()
        } else if g.part(item, "CLOSED_SHELL").is_some() {
            vec![(item, true)]
        } else {
            Vec::new()
        };
        if out.is_empty() {
            return Err(g
                .error(item, "the solid names no shell")
                .with_hint("export the part again"));
        }
        Ok(out)
    }

    /// The metres per unit of the representation that lists `item` (used when no product
    /// places the solid).
    fn unit_of_item(&self, item: u64) -> Result<f64> {
        for (rep, _) in self.g.ids_with_suffix("REPRESENTATION") {
            if let Some((items, ctx)) = self.rep(rep) {
                if items.contains(&item) {
                    return Ok(self.length_unit(ctx, rep)?.metres);
                }
            }
        }
        self.warnings.borrow_mut().push(format!(
            "{}: solid #{item} is in no representation, so it has no unit: read as mm",
            self.g.file.display()
        ));
        Ok(1e-3)
    }

    /// The length unit of a representation context.
    fn length_unit(&self, ctx: u64, rep: u64) -> Result<StepUnit> {
        if let Some(u) = self.unit_cache.borrow().get(&ctx) {
            return Ok(u.clone());
        }
        let g = self.g;
        let units = g
            .part(ctx, "GLOBAL_UNIT_ASSIGNED_CONTEXT")
            .and_then(|p| p.first())
            .map(as_refs);
        let length = units
            .unwrap_or_default()
            .into_iter()
            .find(|u| g.part(*u, "LENGTH_UNIT").is_some());
        let unit = match length {
            Some(u) => self.unit(u, 0)?,
            None => {
                self.warnings.borrow_mut().push(format!(
                    "{}: {} declares no length unit: read as mm",
                    g.file.display(),
                    g.place(rep)
                ));
                StepUnit {
                    name: "mm".into(),
                    metres: 1e-3,
                }
            }
        };
        self.unit_cache.borrow_mut().insert(ctx, unit.clone());
        Ok(unit)
    }

    fn unit(&self, u: u64, depth: usize) -> Result<StepUnit> {
        let g = self.g;
        if depth > 8 {
            return Err(g.error(u, "unit conversions nested too deeply"));
        }
        if let Some(p) = g.part(u, "SI_UNIT") {
            let prefix = p.first().and_then(as_enum);
            let name = p.get(1).and_then(as_enum).unwrap_or("");
            if name != "METRE" {
                return Err(g.error(u, format!("a length unit in .{name}. is not a length")));
            }
            let f = match prefix {
                None => 1.0,
                Some(pre) => si_prefix(pre)
                    .ok_or_else(|| g.error(u, format!("unknown SI prefix .{pre}.")))?,
            };
            return Ok(StepUnit {
                name: si_symbol(prefix.unwrap_or("")).to_string(),
                metres: f,
            });
        }
        if let Some(p) = g.part(u, "CONVERSION_BASED_UNIT") {
            let label = p
                .first()
                .and_then(as_str)
                .unwrap_or("unit")
                .trim()
                .to_lowercase();
            let factor = p
                .get(1)
                .and_then(as_ref)
                .ok_or_else(|| g.error(u, "a conversion-based unit needs a conversion factor"))?;
            let fp = g
                .records(factor)
                .first()
                .map(super::graph::params)
                .unwrap_or(&[]);
            let value = fp.first().and_then(as_real);
            let base = fp.get(1).and_then(as_ref);
            let (Some(value), Some(base)) = (value, base) else {
                return Err(g.error(factor, "a conversion factor needs a value and a unit"));
            };
            let b = self.unit(base, depth + 1)?;
            // Rounded to 15 significant digits: 2.54 cm is 0.0254 m, not 0.025400000000000002.
            let metres: f64 = format!("{:.14e}", value * b.metres)
                .parse()
                .unwrap_or(value * b.metres);
            if !(metres.is_finite() && metres > 0.0) {
                return Err(g.error(
                    factor,
                    format!("conversion factor {value} is not a positive length"),
                ));
            }
            return Ok(StepUnit {
                name: label,
                metres,
            });
        }
        Err(g
            .error(
                u,
                "a length unit that is neither an SI_UNIT nor a CONVERSION_BASED_UNIT",
            )
            .with_hint("export the part in millimetres or inches"))
    }

    /// `AXIS2_PLACEMENT_3D` → isometry, its location scaled by `metres`.
    fn placement(&self, id: u64, metres: f64) -> Result<Isometry3<f64>> {
        let g = self.g;
        let p = g
            .part(id, "AXIS2_PLACEMENT_3D")
            .ok_or_else(|| g.error(id, "expected an AXIS2_PLACEMENT_3D"))?;
        let point = |i: usize, kind: &str| -> Result<Option<Vector3<f64>>> {
            let Some(r) = p.get(i).and_then(as_ref) else {
                return Ok(None);
            };
            let v = g
                .part(r, kind)
                .and_then(|q| q.get(1))
                .and_then(as_reals)
                .filter(|v| v.len() == 3 && v.iter().all(|x| x.is_finite()))
                .ok_or_else(|| g.error(r, format!("expected a 3-D {kind}")))?;
            Ok(Some(Vector3::new(v[0], v[1], v[2])))
        };
        let loc = point(1, "CARTESIAN_POINT")?.unwrap_or_else(Vector3::zeros) * metres;
        let z = point(2, "DIRECTION")?.unwrap_or_else(Vector3::z);
        let x0 = point(3, "DIRECTION")?.unwrap_or_else(Vector3::x);
        let Some(z) = z.try_normalize(1e-12) else {
            return Err(g.error(id, "its axis has zero length"));
        };
        let mut x = x0 - z * z.dot(&x0);
        if x.norm() < 1e-9 {
            x = if z.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            x -= z * z.dot(&x);
        }
        let x = x.normalize();
        let y = z.cross(&x);
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
        Ok(Isometry3::from_parts(
            Translation3::from(loc),
            UnitQuaternion::from_rotation_matrix(&rot),
        ))
    }

    /// Pose of a component occurrence in its parent's frame.
    fn occurrence_pose(&self, nauo: u64, parent: u64, child: u64) -> Result<Isometry3<f64>> {
        let g = self.g;
        let Some(&rr) = self.idx.placements.get(&nauo) else {
            if self.reps_of(child).is_empty() && !self.idx.children.contains_key(&child) {
                return Ok(Isometry3::identity());
            }
            self.warnings.borrow_mut().push(format!(
                "{}: {} has no placement (CONTEXT_DEPENDENT_SHAPE_REPRESENTATION): placed at the parent's origin",
                g.file.display(),
                g.place(nauo)
            ));
            return Ok(Isometry3::identity());
        };
        let r = g
            .part(rr, "REPRESENTATION_RELATIONSHIP")
            .ok_or_else(|| g.error(rr, "expected a REPRESENTATION_RELATIONSHIP"))?;
        let (Some(rep1), Some(rep2)) = (r.get(2).and_then(as_ref), r.get(3).and_then(as_ref))
        else {
            return Err(g.error(
                rr,
                "a representation relationship needs two representations",
            ));
        };
        let t = g
            .part(rr, "REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION")
            .and_then(|p| p.first())
            .and_then(as_ref)
            .ok_or_else(|| g.error(rr, "the component placement has no transformation"))?;
        let idt = g.part(t, "ITEM_DEFINED_TRANSFORMATION").ok_or_else(|| {
            g.error(t, "only ITEM_DEFINED_TRANSFORMATION placements are read")
                .with_hint("export the assembly with AXIS2_PLACEMENT_3D component placements")
        })?;
        let (Some(item1), Some(item2)) = (idt.get(2).and_then(as_ref), idt.get(3).and_then(as_ref))
        else {
            return Err(g.error(t, "an item-defined transformation needs two placements"));
        };
        // rep_1 is the component's by the standard; some writers swap them.
        let child_reps = self.reps_of(child);
        let parent_reps = self.reps_of(parent);
        let swapped = !child_reps.contains(&rep1)
            && (child_reps.contains(&rep2) || parent_reps.contains(&rep1));
        let (child_item, child_rep, parent_item, parent_rep) = if swapped {
            (item2, rep2, item1, rep1)
        } else {
            (item1, rep1, item2, rep2)
        };
        let unit = |rep: u64| -> Result<f64> {
            match self.rep(rep) {
                Some((_, c)) => Ok(self.length_unit(c, rep)?.metres),
                None => Err(g.error(rep, "expected a shape representation")),
            }
        };
        let parent_place = self.placement(parent_item, unit(parent_rep)?)?;
        let child_place = self.placement(child_item, unit(child_rep)?)?;
        Ok(parent_place * child_place.inverse())
    }
}

/// A key that tells two poses apart (to skip a solid reached twice at the same place).
fn pose_key(p: &Isometry3<f64>) -> [i64; 7] {
    let t = p.translation.vector;
    let q = p.rotation.coords;
    let k = |x: f64| (x * 1e9).round() as i64;
    [k(t.x), k(t.y), k(t.z), k(q.x), k(q.y), k(q.z), k(q.w)]
}
