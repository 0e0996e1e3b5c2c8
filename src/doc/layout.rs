//! The layout document (`clampwise.layout/1`, JSON): what `clampwise plan` writes — the
//! table and kit, the parts and their poses, part–part contacts, the chosen elements with
//! their bores, positions and contacts, the quality figures with their bounds and how they
//! were computed, force targets for the load cases, the bill of elements. The full
//! specification is `formats/layout.md`.
//!
//! Everything is in the world (table) frame, in **metres and radians** (orientations of
//! elements about the bore axis in degrees, as the shop reads them). So that anyone can
//! re-check a layout without our code, the flat list [`LayoutDoc::contacts`] holds every
//! contact the quality was computed from, and [`LayoutDoc::bodies`] the torque reference
//! and characteristic length of each body: the wrenches follow from these alone.
//!
//! An infeasible layout (`"status": "infeasible"`) is a valid document too: it carries the
//! reason, the best quality reached (if any) and, for each body that can still move, the
//! twist along which it moves.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Point3, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::common::{self, Problems};
use super::grasp::{ForceModelName, ModelName};
use super::job::MeasureName;
use crate::error::{Problem, Result};
/// The space of a layout (`planar` or `spatial`), re-exported for the layout's readers.
pub use crate::wrench::Space;
use crate::wrench::{BodyFrame, Contact, ContactModel};

/// The format tag of this document type and version.
pub const LAYOUT_FORMAT: &str = "clampwise.layout/1";

/// Relative tolerance when checking `lower ≤ value ≤ upper` of a figure.
pub const BOUND_TOLERANCE: f64 = 1e-9;

/// Outcome of the planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum LayoutStatus {
    /// A layout that immobilizes every part with the stated quality.
    Ok,
    /// No layout with this kit reaches closure / the target (exit code 1).
    Infeasible,
}

/// A fixture layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LayoutDoc {
    /// `clampwise.layout/1`.
    pub format: String,
    /// `ok` or `infeasible`.
    pub status: LayoutStatus,
    /// Why the layout is infeasible (required then), in plain words.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The job's name.
    pub job: String,
    /// The tool that wrote the document.
    pub tool: ToolInfo,
    /// Seed of the randomized algorithms.
    pub seed: u64,
    /// `planar` or `spatial`.
    pub space: Space,
    /// The unit the job was written in (`mm`, `m`, `in`), for drawings; the document
    /// itself is always in metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub job_units: Option<String>,
    /// Every input file with its SHA-256 (job, parts, meshes, kit), sorted by path.
    #[serde(default)]
    pub inputs: Vec<InputFile>,
    /// Name of the kit.
    pub kit: String,
    /// The table.
    pub table: TableInfo,
    /// The parts, their poses and resting faces.
    pub parts: Vec<LayoutPart>,
    /// Torque reference and characteristic length of every body (index = body index).
    pub bodies: Vec<LayoutBody>,
    /// Part–part contacts of the assembly.
    #[serde(default)]
    pub part_contacts: Vec<PartContact>,
    /// The chosen elements.
    #[serde(default)]
    pub elements: Vec<LayoutElement>,
    /// Every contact the quality was computed from (elements and part–part), world frame,
    /// metres.
    #[serde(default)]
    pub contacts: Vec<FlatContact>,
    /// The optimized quality figure (absent when no closure layout was found).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quality: Option<Quality>,
    /// The ellipsoid measure (frame-independent, §2.3) of the final layout.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ellipsoid: Option<EllipsoidFigure>,
    /// The nasty-finger measure (§2.1.1) of the final layout.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nasty: Option<Figure>,
    /// Force targets per load case.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub force_targets: Vec<ForceTarget>,
    /// The deterministic-locating property.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locating: Option<Locating>,
    /// The clamp forces that hold the process loads (with the safety factor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clamping: Option<Clamping>,
    /// Can each part be put in and taken out along the loading direction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loading: Option<LoadingCheck>,
    /// Machining keep-outs and what they excluded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub access: Option<Access>,
    /// Number of candidates (element, bore, orientation) considered.
    #[serde(default)]
    pub candidates: usize,
    /// Candidates dropped, by reason (`interference`, `table-edge`, `stroke`, `reach`, …).
    #[serde(default)]
    pub dropped: BTreeMap<String, usize>,
    /// Quality against number of elements (the cover's trade-off curve).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tradeoff: Vec<TradeoffPoint>,
    /// The point of `tradeoff` that is the chosen layout: its number of elements (the
    /// curve's qualities are the selection's measure with the selection's cone
    /// discretization, certified lower bounds; the chosen layout's own figure is `quality`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tradeoff_chosen: Option<usize>,
    /// The figure the projections draw (planar jobs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench_space: Option<WrenchSpaceInfo>,
    /// Optional 2-D projections of the wrench space for drawings.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub projections: Vec<Projection>,
    /// For each body that can still move (infeasible layouts): the twist it moves along.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub twists: Vec<Twist>,
    /// The gripper program, when one was written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<GripperResult>,
    /// Why the job's gripper program was not written although the layout is feasible: the
    /// gripper cannot grasp the part, or the held part would run into the fixture on its
    /// way from pick to place.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper_problem: Option<GripperProblem>,
    /// Assembly frame → table frame (the scene poses the bodies' meshes by it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<LayoutPose>,
    /// The job's mechanics as the figures assume them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mechanics: Option<MechanicsInfo>,
    /// The force budget behind the headline's newtons.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_budget: Option<ForceBudget>,
    /// Bill of elements: kit entries and counts.
    #[serde(default)]
    pub bill: Vec<BillEntry>,
    /// Files written with this layout (names relative to the layout's folder).
    #[serde(default)]
    pub outputs: Vec<String>,
    /// Warnings for the reviewer.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// The tool that wrote a document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ToolInfo {
    /// `clampwise`.
    pub name: String,
    /// Its version.
    pub version: String,
}

impl Default for ToolInfo {
    fn default() -> Self {
        ToolInfo {
            name: "clampwise".into(),
            version: crate::VERSION.into(),
        }
    }
}

/// One input file and its hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InputFile {
    /// The path as the job names it (relative to the job file where possible).
    pub path: String,
    /// Lower-case hex SHA-256 of the file's bytes.
    pub sha256: String,
    /// The path relative to the layout file's folder (absolute when no relative path
    /// exists), so the file can be found from the layout alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_layout: Option<String>,
}

/// The table of a layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TableInfo {
    /// Kit name.
    pub kit: String,
    /// Distance between neighbouring bores, m.
    pub pitch: f64,
    /// Bore diameter, m.
    pub bore_diameter: f64,
    /// Number of bores along x and y.
    pub extent: [u32; 2],
    /// Bore pattern (`grid`, …), as the kit names it.
    pub pattern: String,
    /// Table plate thickness, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    /// World position of bore `[0, 0]` (the table top is at its z), m.
    #[serde(default)]
    pub origin: [f64; 3],
    /// The plate outline on the table top, `[min x, min y]` and `[max x, max y]`, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate: Option<[[f64; 2]; 2]>,
    /// Every bore of the table (label `i,j`, `i,j+` for centre bores; position, m).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bores: Vec<TableBore>,
}

/// One bore of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TableBore {
    /// `i,j` (grid) or `i,j+` (centre of a grid cell).
    pub label: String,
    /// Centre on the table top, m.
    pub position: [f64; 2],
}

/// A pose: translation, roll–pitch–yaw and (optionally) the 4×4 matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LayoutPose {
    /// Translation, m.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw in **radians** (extrinsic x, y, z, as URDF).
    pub rpy: [f64; 3],
    /// The homogeneous matrix, row-major (redundant with xyz/rpy; for scripts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matrix: Option<[[f64; 4]; 4]>,
}

/// A part placed on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LayoutPart {
    /// Part id from the job.
    pub id: String,
    /// Part file as the job names it.
    pub source: String,
    /// Indices of the bodies of this part (one, or one per URDF link).
    pub bodies: Vec<usize>,
    /// Pose of the part's frame in the world.
    pub pose: LayoutPose,
    /// The resting face used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resting_face: Option<RestingFaceInfo>,
    /// Mass, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// What `clampwise inspect` reports for the part file, as loaded at planning.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inspect: Option<PartInspection>,
}

/// What was loaded from one part file (the figures of `clampwise inspect`, in the part's
/// own frame, metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PartInspection {
    /// `urdf`, `mesh` or `profile`.
    pub kind: String,
    /// The unit the file's numbers were read in (`m`, `mm`, `in`).
    pub units: String,
    /// The bodies (one per URDF link, one for a mesh; none for a profile).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodyInspection>,
    /// The planar profile, for profile parts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileInspection>,
    /// Warnings of the loader.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// One loaded body as `clampwise inspect` reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BodyInspection {
    /// Link or file name.
    pub name: String,
    /// Where the geometry came from (`mesh`, `box`, …).
    pub geometry: String,
    /// Mesh vertices.
    pub vertices: usize,
    /// Mesh triangles.
    pub faces: usize,
    /// Volume, m³.
    pub volume: f64,
    /// Centre of mass, m.
    pub center_of_mass: [f64; 3],
    /// Bounding box `[min, max]`, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bbox: Option<[[f64; 3]; 2]>,
    /// Largest distance from the centre of mass to a vertex, m.
    pub characteristic_length: f64,
    /// True when the mesh is closed.
    pub watertight: bool,
    /// Mass given by the file, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Display colour `[r, g, b]` (0..1) given by the file (STEP presentation styles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<[f64; 3]>,
    /// Warnings about this body.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// A planar profile as `clampwise inspect` reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfileInspection {
    /// Vertices (counter-clockwise), m.
    pub vertices: Vec<[f64; 2]>,
    /// Area, m².
    pub area: f64,
    /// Centroid, m.
    pub centroid: [f64; 2],
    /// True when convex.
    pub convex: bool,
}

/// Which face the part rests on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RestingFaceInfo {
    /// Index among the stable resting faces (most stable first).
    pub index: usize,
    /// The face's outward normal in the part's frame (points down onto the table).
    pub normal: [f64; 3],
}

/// Torque reference and characteristic length of one body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LayoutBody {
    /// Body name (part id, or part id / link name).
    pub id: String,
    /// The part it belongs to.
    pub part: String,
    /// Torque reference point, world frame, m.
    pub torque_reference: [f64; 3],
    /// Characteristic length ℓ, m.
    pub characteristic_length: f64,
    /// Top-view outline: the loops of the body's cross-section at mid-height, table frame,
    /// m (what the drawing shows).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outline: Vec<Vec<[f64; 2]>>,
    /// SHA-256 of the body's mesh as the scene holds it (assembly frame; vertices as
    /// little-endian f64 x, y, z, then triangles as little-endian u32 triples).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_sha256: Option<String>,
    /// Display colour `[r, g, b]`, each in 0..1, as the part file gives it (STEP
    /// presentation styles); absent when the file gives none (the scene and report then
    /// use their default part colour).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<[f64; 3]>,
    /// For a part fastened into one rigid body (`rigid = true`): the bodies it was made
    /// of, in mesh order (the mesh's first `triangles` triangles are the first one's, and
    /// so on), so the scene and the report can still show each with its name and colour.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub components: Vec<LayoutComponent>,
}

/// One of the bodies fastened into a rigid body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LayoutComponent {
    /// Its name as loaded (a STEP instance path, a URDF link).
    pub name: String,
    /// Its number of triangles in the body's mesh.
    pub triangles: usize,
    /// Its display colour `[r, g, b]` (0..1), when the part file gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<[f64; 3]>,
}

/// `#rrggbb` of an RGB colour with components in 0..1 (clamped; NaN as 0).
pub fn hex_color(c: &[f64; 3]) -> String {
    let byte = |x: f64| -> u8 {
        if x.is_nan() {
            0
        } else {
            (x.clamp(0.0, 1.0) * 255.0).round() as u8
        }
    };
    format!("#{:02x}{:02x}{:02x}", byte(c[0]), byte(c[1]), byte(c[2]))
}

/// A contact between two parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PartContact {
    /// The two bodies; the normal is the inward normal of the first.
    pub bodies: [usize; 2],
    /// Point, world frame, m.
    pub point: [f64; 3],
    /// Inward unit normal of `bodies[0]`.
    pub normal: [f64; 3],
    /// Contact model.
    pub model: ModelName,
    /// Friction coefficient (0 when frictionless).
    pub mu: f64,
}

/// One contact of an element with a part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ElementContact {
    /// The body touched.
    pub body: usize,
    /// Point, world frame, m.
    pub point: [f64; 3],
    /// Inward unit normal of the body (the direction the element pushes).
    pub normal: [f64; 3],
}

/// A chosen fixture element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LayoutElement {
    /// Id in this layout (`E1`, `E2`, …), used by `contacts[].source` and force targets.
    pub id: String,
    /// Element kind as the kit names it (`locator-pin`, `side-clamp`, …).
    pub kind: String,
    /// The kit entry (element id in the kit).
    pub kit_entry: String,
    /// Bore indices `[i, j]` on the lattice.
    pub bore: [i64; 2],
    /// Position of the element's base (bore centre on the table top), world, m.
    pub position: [f64; 3],
    /// Rotation about the bore axis, degrees (0 = the element's +x along the table's +x).
    pub orientation_deg: f64,
    /// Rated force, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rated_force: Option<f64>,
    /// Cost used by the selection.
    pub cost: f64,
    /// Its contacts with the parts.
    pub contacts: Vec<ElementContact>,
    /// The bore's label (`i,j`, or `i,j+` for a centre bore).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bore_label: Option<String>,
    /// The element's solids in its own frame (origin at the bore centre on the table top,
    /// +x along `orientation_deg`), m: what the drawing and the scene show.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub solids: Vec<ElementSolid>,
}

/// One solid of a placed element, in the element frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum ElementSolid {
    /// An upright cylinder (axis z).
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Height, m.
        height: f64,
        /// Centre, m.
        center: [f64; 3],
    },
    /// An axis-aligned box.
    Box {
        /// Size along x, y, z, m.
        size: [f64; 3],
        /// Centre, m.
        center: [f64; 3],
    },
}

/// One contact of the flat list, everything needed to rebuild its wrenches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FlatContact {
    /// The body the force acts on.
    pub body: usize,
    /// For a part–part contact, the body that receives the reaction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reaction_body: Option<usize>,
    /// Point, world frame, m.
    pub point: [f64; 3],
    /// Inward unit normal of `body`.
    pub normal: [f64; 3],
    /// Contact model.
    pub model: ModelName,
    /// Friction coefficient (0 when frictionless).
    pub mu: f64,
    /// Torsion coefficient γ, m (`soft` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsion: Option<f64>,
    /// Where it comes from: an element id (`E3`), `table` (support), or `body N` for a
    /// part–part contact.
    pub source: String,
    /// `locator` (table, part–part, pins, stops, rest buttons) or `clamp`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<String>,
}

/// The main quality figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Quality {
    /// The measure.
    pub measure: MeasureName,
    /// The force model.
    pub force_model: ForceModelName,
    /// The value ρ (0 when not in closure).
    pub value: f64,
    /// A proven lower bound.
    pub lower: f64,
    /// A proven upper bound.
    pub upper: f64,
    /// True when `value` is exact (lower = upper up to the solver tolerance).
    pub exact: bool,
    /// How it was computed (`hull-facets`, `lp`, `socp`, …).
    pub method: String,
    /// Conservative friction-discretization loss factor (1 without friction).
    pub loss_factor: f64,
    /// Friction cone discretization used.
    pub cone_points: usize,
}

/// A secondary quality figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Figure {
    /// The value.
    pub value: f64,
    /// A lower bound.
    pub lower: f64,
    /// An upper bound.
    pub upper: f64,
    /// True when exact.
    pub exact: bool,
    /// How it was computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
}

/// The ellipsoid measure and its optimal torque reference points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EllipsoidFigure {
    /// The value.
    pub value: f64,
    /// A lower bound.
    pub lower: f64,
    /// An upper bound.
    pub upper: f64,
    /// True when exact.
    pub exact: bool,
    /// The optimal torque reference of every body, world frame, m.
    pub reference_points: Vec<[f64; 3]>,
    /// How it was computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
}

/// The force one element must supply in one load case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ElementForce {
    /// Element id (or the `source` of a contact).
    pub element: String,
    /// Normal force, N.
    pub force: f64,
    /// force / rated force (absent when the element has no rating).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub utilization: Option<f64>,
}

/// Force targets for one load case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceTarget {
    /// Name of the load case.
    pub load: String,
    /// The external wrench, per body block `[f (N), τ (N·m)]`, world frame.
    pub wrench: Vec<f64>,
    /// Forces per element (at most d non-zero, Thm 2.1.1).
    pub forces: Vec<ElementForce>,
    /// Largest utilization over the elements.
    pub utilization: f64,
    /// True when every force is within its element's rating.
    pub feasible: bool,
}

/// The deterministic-locating property (3-2-1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Locating {
    /// Do the locators (without clamps) fix the position to first order?
    pub locators_fix_position: bool,
    /// Do the clamps push the parts toward the locators?
    pub clamps_toward_locators: bool,
    /// Both of the above.
    pub deterministic: bool,
    /// Rank of the locators' frictionless contact wrenches (table supports, part–part
    /// contacts, pins, stops, plate locators, rest buttons and supports).
    #[serde(default)]
    pub rank: usize,
    /// Dimension of the wrench space (full rank fixes the position to first order).
    #[serde(default)]
    pub dimension: usize,
    /// Explanation for the reviewer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// The job's locating mode: `deterministic` (a requirement of the layout) or
    /// `closure` (reported only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<String>,
    /// Locators and clamp pushes together are in frictionless form closure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub form_closure: Option<bool>,
    /// Every clamp presses over support (its line of action meets the part inside the
    /// polygon of the locators that oppose it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clamps_over_support: Option<bool>,
    /// Condition number σ_max/σ_min of the locator Jacobian (full rank only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<f64>,
    /// `Σ ln σⱼ` of the locator Jacobian (D-optimality: larger is better; full rank only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_volume: Option<f64>,
    /// Per body, the locator contacts per datum face, largest first (`3-2-1` for a prism).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub schemes: Vec<String>,
    /// Which face each locator contact touches.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub locators: Vec<LocatorFace>,
    /// Clamps that fail a locating requirement, and why.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clamp_issues: Vec<ClampIssue>,
    /// The position error of the critical features from the locators' tolerances.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub feature_errors: Vec<FeatureError>,
}

/// The clamp forces that hold the cut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Clamping {
    /// True when every load case is held within every element's rating.
    pub feasible: bool,
    /// Factor on the process loads (gravity is not factored).
    pub safety_factor: f64,
    /// The set force of each clamp.
    pub forces: Vec<ClampSetting>,
    /// The largest utilization of any rated element (force / rating).
    pub utilization: f64,
    /// The load case that needs the most clamp force, when any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub governing: Option<String>,
    /// Why not feasible: the elements over their rating, or the loads no clamp force holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// One clamp's required force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClampSetting {
    /// The clamp's element id.
    pub clamp: String,
    /// Required set force, newtons.
    pub force_n: f64,
    /// Its rating, newtons.
    pub rated_n: f64,
    /// Force / rating.
    pub utilization: f64,
}

/// The loading check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LoadingCheck {
    /// The direction the parts leave along (table frame, unit).
    pub direction: [f64; 3],
    /// True when every part can be taken out (clamps released) and put in.
    pub clear: bool,
    /// Body indices in an order the parts can be put in (first first).
    pub order: Vec<usize>,
    /// What blocks the parts that cannot leave.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub blocked: Vec<Blocked>,
}

/// A part that cannot leave, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Blocked {
    /// The body.
    pub body: usize,
    /// What is in the way.
    pub reason: String,
}

/// Machining access.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Access {
    /// The keep-out volumes, table frame.
    pub keepouts: Vec<KeepoutDoc>,
    /// Candidates dropped because they entered a keep-out (at the chosen placement).
    pub dropped: usize,
}

/// One keep-out volume.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KeepoutDoc {
    /// The machining operation's name.
    pub name: String,
    /// The body machined.
    pub body: usize,
    /// Its oriented boxes.
    pub boxes: Vec<KeepoutBoxDoc>,
    /// Its top view: the convex hull of the boxes' corners on the table plane (metres,
    /// counter-clockwise), as the drawing shades it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub footprint: Vec<[f64; 2]>,
}

/// An oriented box of a keep-out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KeepoutBoxDoc {
    /// `tool` or `holder`.
    pub what: String,
    /// Centre, table frame, metres.
    pub center: [f64; 3],
    /// The box's axes (unit vectors, table frame), the third along the tool.
    pub axes: [[f64; 3]; 3],
    /// Half extents along the axes, metres.
    pub half: [f64; 3],
}

/// A locator contact and the datum face it touches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LocatorFace {
    /// Index into the layout's flat `contacts` list.
    pub contact: usize,
    /// Its source (`table`, `E1`, `body 0`).
    pub source: String,
    /// The body located.
    pub body: usize,
    /// The face touched, by its outward normal in the table frame (`-z`, `+x`, …, or the
    /// rounded normal when it is not along an axis).
    pub face: String,
    /// `primary`, `secondary`, `tertiary` (by the number of locators on the face), or
    /// `extra`.
    pub datum: String,
}

/// A clamp that fails a locating requirement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClampIssue {
    /// The clamp's element id.
    pub clamp: String,
    /// Why (`not balanced by the locators`, `not over support`).
    pub reason: String,
}

/// The position error of one critical feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FeatureError {
    /// The feature's name (`corner 3 of body 0` for the default features).
    pub feature: String,
    /// The body.
    pub body: usize,
    /// Worst case of the displacement over the locators' tolerance box, millimetres.
    pub worst_mm: f64,
    /// RMS displacement with independent uniform locator errors, millimetres.
    pub rms_mm: f64,
    /// True when the worst case was found exactly (vertex enumeration), false when it is
    /// the per-component bound.
    #[serde(default)]
    pub exact: bool,
    /// The feature's tolerance, millimetres, when the job gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance_mm: Option<f64>,
}

/// One point of the trade-off curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TradeoffPoint {
    /// Number of elements.
    pub elements: usize,
    /// Best quality found with that many.
    pub quality: f64,
}

/// A 2-D projection of the wrench space (for drawings).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Projection {
    /// The body.
    pub body: usize,
    /// Names of the two axes (`fx`, `fy`, `tz`, …).
    pub axes: [String; 2],
    /// The projected wrenches.
    pub points: Vec<[f64; 2]>,
    /// Outline of the feasible wrench set's projection (counter-clockwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outline: Vec<[f64; 2]>,
    /// The nearest facet's vertices, projected.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub facet: Vec<[f64; 2]>,
    /// Foot of the perpendicular from the origin to the nearest facet, projected.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot: Option<[f64; 2]>,
    /// Radius of the largest ball (ball measure), drawn as a circle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
}

/// The wrench-space figure of a planar layout: the measure whose nearest facet the
/// projections mark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WrenchSpaceInfo {
    /// The measure of the nearest facet (the layout's own, or `ball` when it needs the
    /// part boundary or the loads).
    pub measure: String,
    /// True when the layout's measure was replaced by the ball for the drawing.
    pub fallback: bool,
    /// Its value.
    pub value: f64,
    /// True when the origin is inside the feasible wrench set.
    pub closure: bool,
    /// Number of wrenches.
    pub wrenches: usize,
    /// Number of contacts.
    pub contacts: usize,
    /// Sources of the contacts whose wrenches span the nearest facet.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub facet_sources: Vec<String>,
    /// Distance of the nearest facet from the origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub facet_offset: Option<f64>,
}

/// The job's mechanics as the figures assume them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MechanicsInfo {
    /// True when gravity loads the parts.
    pub gravity: bool,
    /// Density used for parts without a mass, kg/m³.
    pub density: f64,
}

/// The force budget behind the headline's newtons: the largest budget that keeps every
/// rated element within its rating.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceBudget {
    /// The budget, N.
    pub newtons: f64,
    /// The element whose rating sets it.
    pub element: String,
    /// How it was found, in words.
    pub rule: String,
}

/// A direction along which a body can still move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Twist {
    /// The body.
    pub body: usize,
    /// Twist `[v, ω]` (spatial) or `[v_x, v_y, ω]` (planar), normalized, torque-scaled
    /// like the wrenches.
    pub twist: Vec<f64>,
    /// Plain-words description (`slides along +x`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

/// What the gripper program does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperResult {
    /// The program file (relative to the layout).
    pub program: String,
    /// The gripped part's id.
    #[serde(default)]
    pub part: String,
    /// Final jaw orientation, degrees counter-clockwise from the part's +x axis.
    pub final_orientation_deg: f64,
    /// Final jaw opening, m.
    pub width: f64,
    /// Starting jaw orientation, degrees.
    #[serde(default)]
    pub theta0_deg: f64,
    /// Turning direction of the search (`ccw` or `cw`).
    #[serde(default)]
    pub direction: String,
    /// Number of beam transitions in the simulated acquisition.
    #[serde(default)]
    pub transitions: usize,
    /// Samples `[θ (deg), d(θ) (m)]` of the exact diameter function of the gripped
    /// cross-section over `[0, 180)` degrees (for the report's plot).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub diameter: Vec<[f64; 2]>,
    /// Local minima of the diameter function: `[θ (deg), d (m)]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub minima: Vec<[f64; 2]>,
    /// Local maxima of the diameter function: `[θ (deg), d (m)]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub maxima: Vec<[f64; 2]>,
    /// The valley the acquisition ends in: `[θ_lo, θ_hi]` degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valley_deg: Option<[f64; 2]>,
    /// The simulated acquisition, one row per transition (the log fields of §6.1.2).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trace: Vec<GripperTraceRow>,
}

/// What kept the planner from writing the gripper program.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GripperProblemKind {
    /// Algorithm 1 cannot grasp the part with this gripper (too wide for the jaws, smaller
    /// than the beams, or a valley the beams cannot resolve), decided before simulating.
    Refused,
    /// The simulated acquisition did not end in a grasp (no part, iteration limit, step
    /// budget, round part).
    NoGrasp,
    /// The held part runs into fixture elements on the transfer at the safe height.
    TransferCollision,
}

/// Why the gripper program was not written (the layout itself may be fine).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperProblem {
    /// The gripped part's id.
    pub part: String,
    /// What went wrong.
    pub kind: GripperProblemKind,
    /// In plain words, with what would fix it.
    pub reason: String,
    /// For a transfer collision: the elements hit, in the order of the layout.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub collisions: Vec<TransferHit>,
}

/// An element the held part runs into on the transfer from pick to place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TransferHit {
    /// The element's id (`E1`, …).
    pub element: String,
    /// Where along the transfer it is first hit: 0 at the pick, 1 over the placement.
    pub at: f64,
    /// The gripper centre there, table frame, m.
    pub centre: [f64; 2],
    /// How far the element's top reaches above the held part's bottom, m.
    pub overlap_height: f64,
}

/// One transition of the simulated acquisition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperTraceRow {
    /// Table X, m.
    pub x: f64,
    /// Table Y, m.
    pub y: f64,
    /// Jaw orientation, degrees.
    pub orientation_deg: f64,
    /// Jaw opening, m.
    pub width: f64,
    /// State of Algorithm 1 (0–8).
    pub state: u8,
}

/// One line of the bill of elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BillEntry {
    /// Kit entry.
    pub kit_entry: String,
    /// How many.
    pub count: usize,
    /// Description from the kit.
    pub description: String,
}

impl LayoutDoc {
    /// The contact-force budget `F` (N) that keeps every rated element within its rating
    /// under the layout's force model, with the element that sets it: `sum` and `groups` —
    /// the smallest rated force; `max` — the smallest rated force divided by that
    /// element's number of contacts. `None` when no element has a rating or the layout has
    /// no quality.
    pub fn compute_force_budget(&self) -> Option<ForceBudget> {
        let q = self.quality.as_ref()?;
        let mut best: Option<(f64, String)> = None;
        for e in &self.elements {
            let Some(r) = e.rated_force else { continue };
            let n = self
                .contacts
                .iter()
                .filter(|c| c.source == e.id)
                .count()
                .max(1);
            let f = match q.force_model {
                ForceModelName::Sum | ForceModelName::Groups => r,
                ForceModelName::Max => r / n as f64,
            };
            if f.is_finite() && f > 0.0 && best.as_ref().is_none_or(|b| f < b.0) {
                best = Some((f, e.id.clone()));
            }
        }
        best.map(|(newtons, element)| ForceBudget {
            rule: match q.force_model {
                ForceModelName::Max => format!(
                    "{element}'s rating divided by its number of contacts (max force model: each contact at most the budget)"
                ),
                _ => format!("{element}'s rating, the smallest of the rated elements"),
            },
            newtons,
            element,
        })
    }

    /// Parses JSON text (schema only, no meaning checks).
    pub fn parse_only(text: &str, file: &Path) -> Result<Self> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| common::json_error(&e, file))?;
        if let Some(f) = v.get("format").and_then(|f| f.as_str()) {
            if f != LAYOUT_FORMAT {
                return Err(common::unknown_format(f, LAYOUT_FORMAT, file));
            }
        }
        serde_json::from_str(text).map_err(|e| common::json_error(&e, file))
    }

    /// Reads and checks a layout from JSON text (every problem reported at once).
    pub fn from_str(text: &str, file: &Path) -> Result<Self> {
        let doc = Self::parse_only(text, file)?;
        Problems(doc.problems()).into_result(file)?;
        Ok(doc)
    }

    /// Reads and checks a layout file.
    pub fn read(path: &Path) -> Result<Self> {
        Self::from_str(&common::read_text(path)?, path)
    }

    /// The document as pretty JSON (deterministic bytes for equal documents).
    pub fn to_json(&self) -> Result<String> {
        common::to_json_pretty(self)
    }

    /// Writes the document to `path` through a temporary file.
    pub fn write(&self, path: &Path) -> Result<()> {
        common::write_atomic(path, &self.to_json()?)
    }

    /// The flat contacts as wrench-space contacts (for re-verification).
    pub fn to_contacts(&self) -> Vec<Contact> {
        self.contacts
            .iter()
            .map(|c| Contact {
                point: Point3::from(c.point),
                normal: Vector3::from(c.normal),
                body: c.body,
                reaction_body: c.reaction_body,
                model: match c.model {
                    ModelName::Frictionless => ContactModel::Frictionless,
                    ModelName::Coulomb => ContactModel::Coulomb { mu: c.mu },
                    ModelName::Soft => ContactModel::Soft {
                        mu: c.mu,
                        torsion: c.torsion.unwrap_or(0.0),
                    },
                },
            })
            .collect()
    }

    /// The body frames (torque references and characteristic lengths).
    pub fn frames(&self) -> Vec<BodyFrame> {
        self.bodies
            .iter()
            .map(|b| BodyFrame {
                torque_reference: Point3::from(b.torque_reference),
                characteristic_length: b.characteristic_length,
            })
            .collect()
    }

    /// Every problem with the layout's meaning: format, status and reason, finite numbers,
    /// unit normals, body and element references, bounds of the figures, the bill.
    pub fn problems(&self) -> Vec<Problem> {
        let mut p = Problems::new();
        if self.format != LAYOUT_FORMAT {
            p.push(
                "format",
                format!(
                    "unknown format {:?}; this build reads {LAYOUT_FORMAT:?}",
                    self.format
                ),
            );
        }
        match self.status {
            LayoutStatus::Ok => {
                if self.quality.is_none() {
                    p.push("quality", "missing: an ok layout states its quality");
                }
                if self.elements.is_empty() {
                    p.push("elements", "an ok layout has at least one element");
                }
            }
            LayoutStatus::Infeasible => {
                if self.reason.as_deref().is_none_or(|r| r.trim().is_empty()) {
                    p.push("reason", "missing: an infeasible layout says why");
                }
            }
        }
        let nb = self.bodies.len();
        let dim = if self.space == Space::Planar { 3 } else { 6 };
        let body_ok = |p: &mut Problems, place: String, b: usize| {
            if b >= nb {
                p.push(
                    place,
                    format!("body {b} out of range (there are {nb} bodies)"),
                );
            }
        };
        for (i, f) in self.inputs.iter().enumerate() {
            if f.sha256.len() != 64 || !f.sha256.chars().all(|c| c.is_ascii_hexdigit()) {
                p.push(format!("inputs[{i}].sha256"), "not a SHA-256 hex digest");
            }
        }
        let t = &self.table;
        p.positive("table.pitch", t.pitch);
        p.positive("table.bore_diameter", t.bore_diameter);
        p.finite_vec("table.origin", &t.origin, None);
        if t.extent[0] == 0 || t.extent[1] == 0 {
            p.push("table.extent", "an empty lattice");
        }
        let mut part_ids = BTreeMap::new();
        for (i, part) in self.parts.iter().enumerate() {
            let at = format!("parts[{i}]");
            if let Some(j) = part_ids.insert(part.id.as_str(), i) {
                p.push(
                    format!("{at}.id"),
                    format!("{:?} is also parts[{j}]", part.id),
                );
            }
            p.finite_vec(&format!("{at}.pose.xyz"), &part.pose.xyz, None);
            p.finite_vec(&format!("{at}.pose.rpy"), &part.pose.rpy, None);
            if let Some(m) = &part.pose.matrix {
                for (r, row) in m.iter().enumerate() {
                    p.finite_vec(&format!("{at}.pose.matrix[{r}]"), row, None);
                }
            }
            for (j, &b) in part.bodies.iter().enumerate() {
                body_ok(&mut p, format!("{at}.bodies[{j}]"), b);
            }
            if let Some(rf) = &part.resting_face {
                p.unit_vec(&format!("{at}.resting_face.normal"), &rf.normal, 3);
            }
            if let Some(m) = part.mass {
                p.positive(&format!("{at}.mass"), m);
            }
        }
        for (i, b) in self.bodies.iter().enumerate() {
            p.finite_vec(
                &format!("bodies[{i}].torque_reference"),
                &b.torque_reference,
                None,
            );
            p.positive(
                &format!("bodies[{i}].characteristic_length"),
                b.characteristic_length,
            );
            let colors = std::iter::once((format!("bodies[{i}].color"), &b.color)).chain(
                b.components
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (format!("bodies[{i}].components[{k}].color"), &c.color)),
            );
            for (at, c) in colors {
                if let Some(c) = c {
                    if !c.iter().all(|x| (0.0..=1.0).contains(x)) {
                        p.push(at, "components must be numbers in 0..1");
                    }
                }
            }
        }
        for (i, c) in self.part_contacts.iter().enumerate() {
            let at = format!("part_contacts[{i}]");
            body_ok(&mut p, format!("{at}.bodies[0]"), c.bodies[0]);
            body_ok(&mut p, format!("{at}.bodies[1]"), c.bodies[1]);
            if c.bodies[0] == c.bodies[1] {
                p.push(format!("{at}.bodies"), "names the same body twice");
            }
            p.finite_vec(&format!("{at}.point"), &c.point, None);
            p.unit_vec(&format!("{at}.normal"), &c.normal, 3);
            p.non_negative(&format!("{at}.mu"), c.mu);
        }
        let mut element_ids = BTreeMap::new();
        for (i, e) in self.elements.iter().enumerate() {
            let at = format!("elements[{i}]");
            if let Some(j) = element_ids.insert(e.id.as_str(), i) {
                p.push(
                    format!("{at}.id"),
                    format!("{:?} is also elements[{j}]", e.id),
                );
            }
            p.finite_vec(&format!("{at}.position"), &e.position, None);
            if !e.orientation_deg.is_finite() {
                p.push(format!("{at}.orientation_deg"), "not a finite number");
            }
            if let Some(f) = e.rated_force {
                p.positive(&format!("{at}.rated_force"), f);
            }
            p.non_negative(&format!("{at}.cost"), e.cost);
            for b in 0..2 {
                let ext = t.extent[b] as i64;
                if e.bore[b] < 0 || e.bore[b] >= ext {
                    p.push(
                        format!("{at}.bore[{b}]"),
                        format!("bore index {} outside the table (0..{ext})", e.bore[b]),
                    );
                }
            }
            for (j, c) in e.contacts.iter().enumerate() {
                body_ok(&mut p, format!("{at}.contacts[{j}].body"), c.body);
                p.finite_vec(&format!("{at}.contacts[{j}].point"), &c.point, None);
                p.unit_vec(&format!("{at}.contacts[{j}].normal"), &c.normal, 3);
            }
        }
        for (i, c) in self.contacts.iter().enumerate() {
            let at = format!("contacts[{i}]");
            body_ok(&mut p, format!("{at}.body"), c.body);
            if let Some(r) = c.reaction_body {
                body_ok(&mut p, format!("{at}.reaction_body"), r);
                if r == c.body {
                    p.push(format!("{at}.reaction_body"), "equals body");
                }
            }
            p.finite_vec(&format!("{at}.point"), &c.point, None);
            p.unit_vec(&format!("{at}.normal"), &c.normal, 3);
            p.non_negative(&format!("{at}.mu"), c.mu);
            if c.model == ModelName::Frictionless && c.mu != 0.0 {
                p.push(format!("{at}.mu"), "non-zero for a frictionless contact");
            }
            let known = element_ids.contains_key(c.source.as_str())
                || c.source == "table"
                || c.source
                    .strip_prefix("body ")
                    .and_then(|s| s.parse::<usize>().ok())
                    .is_some_and(|b| b < nb);
            if !known {
                p.push(
                    format!("{at}.source"),
                    format!("{:?} names no element, `table` or `body N`", c.source),
                );
            }
        }
        let figure = |p: &mut Problems, at: &str, v: f64, lo: f64, hi: f64| {
            for (name, x) in [("value", v), ("lower", lo), ("upper", hi)] {
                if !x.is_finite() {
                    p.push(format!("{at}.{name}"), "not a finite number");
                }
            }
            let tol = BOUND_TOLERANCE * (1.0 + v.abs());
            if lo > v + tol || v > hi + tol {
                p.push(
                    at,
                    format!("bounds do not hold: {lo} ≤ {v} ≤ {hi} is false"),
                );
            }
        };
        if let Some(q) = &self.quality {
            figure(&mut p, "quality", q.value, q.lower, q.upper);
            if !(q.loss_factor > 0.0 && q.loss_factor <= 1.0) {
                p.push(
                    "quality.loss_factor",
                    format!("is {}; it must be in (0, 1]", q.loss_factor),
                );
            }
        }
        if let Some(e) = &self.ellipsoid {
            figure(&mut p, "ellipsoid", e.value, e.lower, e.upper);
            for (i, r) in e.reference_points.iter().enumerate() {
                p.finite_vec(&format!("ellipsoid.reference_points[{i}]"), r, None);
            }
            if e.reference_points.len() != nb {
                p.push(
                    "ellipsoid.reference_points",
                    format!("has {} points for {nb} bodies", e.reference_points.len()),
                );
            }
        }
        if let Some(n) = &self.nasty {
            figure(&mut p, "nasty", n.value, n.lower, n.upper);
        }
        for (i, ft) in self.force_targets.iter().enumerate() {
            let at = format!("force_targets[{i}]");
            p.finite_vec(&format!("{at}.wrench"), &ft.wrench, Some(dim * nb.max(1)));
            for (j, f) in ft.forces.iter().enumerate() {
                if !f.force.is_finite() {
                    p.push(format!("{at}.forces[{j}].force"), "not a finite number");
                }
                if !element_ids.contains_key(f.element.as_str()) {
                    p.push(
                        format!("{at}.forces[{j}].element"),
                        format!("no element has id {:?}", f.element),
                    );
                }
            }
        }
        for (i, tw) in self.twists.iter().enumerate() {
            body_ok(&mut p, format!("twists[{i}].body"), tw.body);
            p.finite_vec(&format!("twists[{i}].twist"), &tw.twist, Some(dim));
        }
        for (i, pr) in self.projections.iter().enumerate() {
            body_ok(&mut p, format!("projections[{i}].body"), pr.body);
        }
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for e in &self.elements {
            *counts.entry(e.kit_entry.as_str()).or_default() += 1;
        }
        let mut billed: BTreeMap<&str, usize> = BTreeMap::new();
        for b in &self.bill {
            *billed.entry(b.kit_entry.as_str()).or_default() += b.count;
        }
        if counts != billed {
            p.push(
                "bill",
                "does not match the elements (kit entries and counts)",
            );
        }
        p.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_print_as_hex() {
        assert_eq!(hex_color(&[1.0, 0.5, 0.0]), "#ff8000");
        assert_eq!(
            hex_color(&[0.8666666746, 0.3215686381, 0.1568627506]),
            "#dd5228"
        );
        assert_eq!(hex_color(&[f64::NAN, 2.0, -1.0]), "#00ff00");
    }

    #[test]
    fn body_colour_components_are_checked() {
        let mut l = sample();
        l.bodies[0].color = Some([0.2, 0.4, 0.6]);
        assert!(l.problems().is_empty(), "{:?}", l.problems());
        l.bodies[0].color = Some([0.2, 1.5, 0.6]);
        let p = l.problems();
        assert!(p.iter().any(|q| q.place == "bodies[0].color"), "{p:?}");
    }

    /// A small complete layout: a square planar part held by three pins and a clamp.
    pub(crate) fn sample() -> LayoutDoc {
        let contact = |id: &str, p: [f64; 3], n: [f64; 3]| FlatContact {
            body: 0,
            reaction_body: None,
            point: p,
            normal: n,
            model: ModelName::Frictionless,
            mu: 0.0,
            torsion: None,
            source: id.into(),
            role: None,
        };
        LayoutDoc {
            format: LAYOUT_FORMAT.into(),
            status: LayoutStatus::Ok,
            reason: None,
            job: "square".into(),
            tool: ToolInfo::default(),
            seed: 1,
            space: Space::Planar,
            job_units: Some("mm".into()),
            inputs: vec![InputFile {
                path: "job.toml".into(),
                sha256: "0".repeat(64),
                from_layout: None,
            }],
            kit: "metric-16".into(),
            table: TableInfo {
                kit: "metric-16".into(),
                pitch: 0.05,
                bore_diameter: 0.016,
                extent: [10, 8],
                pattern: "grid".into(),
                thickness: Some(0.02),
                origin: [0.0; 3],
                plate: None,
                bores: vec![],
            },
            parts: vec![LayoutPart {
                id: "square".into(),
                source: "square.json".into(),
                bodies: vec![0],
                pose: LayoutPose {
                    xyz: [0.1, 0.1, 0.0],
                    rpy: [0.0, 0.0, 0.0],
                    matrix: None,
                },
                resting_face: None,
                mass: Some(0.5),
                inspect: None,
            }],
            bodies: vec![LayoutBody {
                id: "square".into(),
                part: "square".into(),
                torque_reference: [0.1, 0.1, 0.0],
                characteristic_length: 0.0707,
                outline: vec![],
                mesh_sha256: None,
                color: None,
                components: vec![],
            }],
            part_contacts: vec![],
            elements: vec![LayoutElement {
                id: "E1".into(),
                kind: "locator-pin".into(),
                kit_entry: "pin-d16".into(),
                bore: [1, 2],
                position: [0.05, 0.1, 0.0],
                orientation_deg: 0.0,
                rated_force: Some(5000.0),
                cost: 1.0,
                contacts: vec![ElementContact {
                    body: 0,
                    point: [0.05, 0.1, 0.0],
                    normal: [1.0, 0.0, 0.0],
                }],
                bore_label: None,
                solids: vec![],
            }],
            contacts: vec![contact("E1", [0.05, 0.1, 0.0], [1.0, 0.0, 0.0])],
            quality: Some(Quality {
                measure: MeasureName::Ball,
                force_model: ForceModelName::Sum,
                value: 0.25,
                lower: 0.25,
                upper: 0.25,
                exact: true,
                method: "hull-facets".into(),
                loss_factor: 1.0,
                cone_points: 8,
            }),
            ellipsoid: None,
            nasty: None,
            force_targets: vec![],
            locating: None,
            clamping: None,
            loading: None,
            access: None,
            candidates: 40,
            dropped: BTreeMap::from([("interference".to_string(), 3)]),
            tradeoff: vec![TradeoffPoint {
                elements: 1,
                quality: 0.25,
            }],
            tradeoff_chosen: Some(1),
            wrench_space: None,
            projections: vec![],
            twists: vec![],
            gripper: None,
            gripper_problem: None,
            placement: None,
            mechanics: None,
            force_budget: None,
            bill: vec![BillEntry {
                kit_entry: "pin-d16".into(),
                count: 1,
                description: "locator pin".into(),
            }],
            outputs: vec!["layout.json".into()],
            warnings: vec![],
        }
    }

    #[test]
    fn sample_is_valid_and_loops_back() {
        let d = sample();
        assert_eq!(d.problems(), vec![]);
        let back = LayoutDoc::from_str(&d.to_json().unwrap(), Path::new("l.json")).unwrap();
        assert_eq!(d, back);
        assert_eq!(back.to_contacts().len(), 1);
    }

    #[test]
    fn infeasible_needs_a_reason_and_checks_twists() {
        let mut d = sample();
        d.status = LayoutStatus::Infeasible;
        d.twists = vec![Twist {
            body: 3,
            twist: vec![1.0, 0.0],
            description: None,
        }];
        let places: Vec<String> = d.problems().into_iter().map(|p| p.place).collect();
        assert_eq!(places, vec!["reason", "twists[0].body", "twists[0].twist"]);
    }
}
