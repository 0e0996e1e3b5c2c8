//! The job document (`clampwise.job/1`, TOML): what `clampwise plan` reads — the parts and
//! their poses, how they touch, the table and kit, the mechanics (units, friction, force
//! model, measure, loads), the goal, the placement search, the gripper and the outputs.
//! The full specification with every default is `formats/job.md`.
//!
//! ```toml
//! format = "clampwise.job/1"
//! kit = "system16-metric"
//!
//! [[parts]]
//! id = "bracket"
//! source = "bracket.stl"
//!
//! [goal]
//! kind = "min-cover"
//! quality = 0.05
//! ```
//!
//! Conventions: lengths in `mechanics.units` (default `mm`; URDF files are in metres as
//! the URDF specification says), **every angle in degrees**, forces in newtons, torques in
//! newton-metres, paths relative to the job file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::common::{self, Problems};
use super::grasp::{ForceModelName, ModelName};
use super::kit::{KitDoc, LengthUnit};
use crate::error::{Error, Problem, Result};
use crate::limits::*;
use crate::wrench::{ConeApprox, Space};

/// The format tag of this document type and version.
pub const JOB_FORMAT: &str = "clampwise.job/1";

/// Default part–part contact tolerance in metres (0.05 mm) when `assembly.tolerance` is absent.
pub const DEFAULT_CONTACT_TOLERANCE_M: f64 = 5e-5;
/// Default target quality of `min-cover` goals.
pub const DEFAULT_QUALITY: f64 = 0.05;
/// Default friction discretization (points on the arc / rays per ring).
pub const DEFAULT_CONE_POINTS: usize = 8;
/// Default density of parts without a given mass, kg/m³ (steel).
pub const DEFAULT_DENSITY: f64 = 7850.0;
/// Default rotation step of the placement search, degrees.
pub const DEFAULT_ROTATION_STEP_DEG: f64 = 15.0;
/// Default translation samples per lattice cell and axis.
pub const DEFAULT_TRANSLATION_SAMPLES: usize = 4;
/// Default display thickness of planar profiles, in job units.
pub const DEFAULT_PLANAR_THICKNESS: f64 = 10.0;
/// At most this many `[[features]]` (each costs one accuracy evaluation per locator set).
pub const MAX_FEATURES: usize = 256;
/// At most this many `[[machining]]` operations.
pub const MAX_MACHINING: usize = 64;
/// Standard gravity, m/s², acting along −z.
pub const GRAVITY: f64 = 9.80665;

/// A fixture-planning job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JobDoc {
    /// `clampwise.job/1`.
    pub format: String,
    /// The kit: a name from `fixtures-lib/` (`kit = "system16-metric"`), a path to a kit file
    /// (ending in `.toml`), or an inline `[kit]` table (a `clampwise.kit/1` document).
    pub kit: KitRef,
    /// Name, space and display settings of the job.
    #[serde(default)]
    pub job: JobInfo,
    /// The parts (at least one).
    pub parts: Vec<PartSpec>,
    /// How the parts touch each other.
    #[serde(default)]
    pub assembly: AssemblySpec,
    /// Overrides of the kit's table.
    #[serde(default)]
    pub table: TableOverride,
    /// Units, friction, force model, measure and loads.
    #[serde(default)]
    pub mechanics: Mechanics,
    /// What to optimize.
    #[serde(default)]
    pub goal: Goal,
    /// The placement search on the table.
    #[serde(default)]
    pub placement: Placement,
    /// The gripper that puts the part into its fixture (writes `program.ngc`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<GripperSpec>,
    /// Which files to write.
    #[serde(default)]
    pub outputs: Outputs,
    /// `[fixturing]`: how the layout must locate, hold and release the parts.
    #[serde(default)]
    pub fixturing: Fixturing,
    /// `[[features]]`: critical features whose position error the locating accuracy
    /// reports (default: every body's bounding-box corners).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub features: Vec<FeatureSpec>,
    /// `[[machining]]`: operations whose tool must reach the part; each becomes a keep-out
    /// volume no element, clamp arm or stroke may enter.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub machining: Vec<MachiningSpec>,
}

/// The kit of a job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum KitRef {
    /// A kit name from the fixture library (`system16-metric`), or a path ending in `.toml`.
    Name(String),
    /// An inline kit document.
    Inline(Box<KitDoc>),
}

/// `[job]`: name, space and display settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JobInfo {
    /// Name of the job (default: the job file's folder name).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text for the report.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// `spatial` (default: parts are meshes, wrenches in ℝ^{6k}) or `planar` (parts are
    /// profiles — polygon JSON or DXF — lying on the table, wrenches in ℝ^{3k}).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub space: Option<Space>,
    /// Planar jobs: the height of the profile for drawings and the 3-D scene, job units
    /// (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
}

/// `[[parts]]`: one part file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    /// Identifier, unique in the job (used by loads, contacts and the gripper).
    pub id: String,
    /// Part file, relative to the job file: STEP (`.step`/`.stp`), STL, OBJ, URDF (spatial
    /// jobs), or a polygon JSON (`clampwise.polygon/1`) or DXF profile (planar jobs). A
    /// multi-link URDF gives one body per link, a STEP assembly one body per placed solid.
    pub source: String,
    /// Pose of the part in the assembly frame (default: identity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<Pose>,
    /// Units of STL, OBJ and DXF coordinates when they differ from `mechanics.units`
    /// (URDF is always metres; polygon documents carry their own units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<LengthUnit>,
    /// Mass in kg (default: from the URDF `<inertial>`, else volume × `mechanics.density`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// `package://NAME/…` roots for URDF meshes: NAME → folder (relative to the job file).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub package_path: BTreeMap<String, String>,
    /// Chord tolerance of a STEP part's tessellation, job units (default: min(0.05 mm,
    /// 0.1 % of each body's bounding-box diagonal)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_tolerance: Option<f64>,
    /// Triangle budget of a STEP part file (default 4 000 000; at most
    /// [`crate::limits::MAX_STEP_TRIANGLES`]): a file that needs more fails (exit 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_max_triangles: Option<usize>,
    /// Time budget of a STEP part file's tessellation, seconds (default 60; at most
    /// [`crate::limits::MAX_STEP_TIME_LIMIT_S`]): a file that takes longer fails (exit 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_time_limit: Option<f64>,
    /// `true`: the part's bodies (a STEP assembly's placed solids, a URDF's links) are
    /// fastened together and planned as **one rigid body** named by the part id (bolted
    /// joints hold, whatever clearance the model shows). Default `false`: one body each.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub rigid: bool,
}

/// Budgets of STEP loading given on the command line (`--step-max-triangles`,
/// `--step-time-limit` of `plan` and `batch`); each given one overrides every part's
/// `step_max_triangles` / `step_time_limit`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepBudgetOverride {
    /// Triangle budget per STEP file.
    pub max_triangles: Option<usize>,
    /// Time budget per STEP file, seconds.
    pub time_limit: Option<f64>,
}

impl StepBudgetOverride {
    /// Sets the given budgets on every part of `job`.
    pub fn apply(&self, job: &mut JobDoc) {
        for p in &mut job.parts {
            if let Some(n) = self.max_triangles {
                p.step_max_triangles = Some(n);
            }
            if let Some(t) = self.time_limit {
                p.step_time_limit = Some(t);
            }
        }
    }
}

/// A pose: translation and roll–pitch–yaw (extrinsic x, y, z, as in URDF).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Translation, job units (default 0).
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw in **degrees** (default 0). Planar parts use yaw only.
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// `[assembly]`: part–part contacts.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AssemblySpec {
    /// `"auto"` (default: found from the geometry within `tolerance`), `"none"`, or a
    /// list of `[[assembly.contacts]]`.
    #[serde(default)]
    pub contacts: ContactsSpec,
    /// Distance below which two part surfaces touch, job units (default 0.05 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

/// Part–part contacts: found automatically, none, or listed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum ContactsSpec {
    /// `"auto"` or `"none"`.
    Mode(ContactsMode),
    /// Contacts listed by hand.
    Listed(Vec<ListedContact>),
}

impl Default for ContactsSpec {
    fn default() -> Self {
        ContactsSpec::Mode(ContactsMode::Auto)
    }
}

/// Keyword forms of `assembly.contacts`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ContactsMode {
    /// Find contacts from the meshes (parry contact and distance queries).
    Auto,
    /// The parts do not touch (or their contacts are ignored).
    None,
}

/// One listed part–part contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ListedContact {
    /// The two bodies: part ids, or body indices (in the order the parts' bodies load).
    /// The normal is the inward normal of the first; the second feels the reaction.
    pub bodies: [BodyRef; 2],
    /// Contact point, assembly frame, job units.
    pub point: [f64; 3],
    /// Inward unit normal of the first body.
    pub normal: [f64; 3],
    /// Contact model (default: `coulomb` when `mechanics.part_mu > 0`, else `frictionless`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelName>,
    /// Friction coefficient (default `mechanics.part_mu`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
}

/// A body named by index or by part id.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum BodyRef {
    /// Body index.
    Index(usize),
    /// Part id (the part's first body).
    Id(String),
}

/// `[table]`: overrides of the kit's table.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TableOverride {
    /// Number of bores in x and y (default: the kit's table).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extent: Option<[u32; 2]>,
}

/// The quality measure to optimize (§2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum MeasureName {
    /// Residual radius (Ferrari–Canny ε): the largest ball of wrenches.
    Ball,
    /// Direct sum of one unit ball per body (§2.2).
    BallK,
    /// The part's own boundary wrench set (§2.1.1).
    Nasty,
    /// The job's load wrenches.
    Task,
    /// Unit force and torque along each axis of each body.
    Axes,
    /// The ball measure maximized over the torque reference (§2.3).
    Ellipsoid,
}

impl MeasureName {
    /// Name used in documents.
    pub fn name(self) -> &'static str {
        match self {
            MeasureName::Ball => "ball",
            MeasureName::BallK => "ball-k",
            MeasureName::Nasty => "nasty",
            MeasureName::Task => "task",
            MeasureName::Axes => "axes",
            MeasureName::Ellipsoid => "ellipsoid",
        }
    }
}

fn default_units() -> LengthUnit {
    LengthUnit::Millimetre
}
fn default_true() -> bool {
    true
}
fn default_cone_points() -> usize {
    DEFAULT_CONE_POINTS
}
fn default_force_model() -> ForceModelName {
    ForceModelName::Sum
}
fn default_measure() -> MeasureName {
    MeasureName::Ball
}
fn default_density() -> f64 {
    DEFAULT_DENSITY
}

/// `[mechanics]`: units, friction, force model, measure and loads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Mechanics {
    /// Unit of every length in the job and of STL/OBJ/DXF files: `mm` (default), `m`, `in`.
    #[serde(default = "default_units")]
    pub units: LengthUnit,
    /// Friction coefficient of fixture contacts (default 0: frictionless, conservative).
    #[serde(default)]
    pub mu: f64,
    /// Friction coefficient of part–part contacts (default 0: frictionless).
    #[serde(default)]
    pub part_mu: f64,
    /// Friction cone discretization (default 8).
    #[serde(default = "default_cone_points")]
    pub cone_points: usize,
    /// `unit-forces` (default, §2.1.3) or `edges-only` (§2.1.4).
    #[serde(default)]
    pub cone_approx: ConeApprox,
    /// `sum` (default), `max`, or `groups` (one group per fixture element).
    #[serde(default = "default_force_model")]
    pub force_model: ForceModelName,
    /// `ball` (default), `ball-k`, `nasty`, `task`, `axes`, `ellipsoid`.
    #[serde(default = "default_measure")]
    pub measure: MeasureName,
    /// Add a load case `gravity` with every part's weight (default true).
    #[serde(default = "default_true")]
    pub gravity: bool,
    /// Density of parts without a mass, kg/m³ (default 7850, steel).
    #[serde(default = "default_density")]
    pub density: f64,
    /// Load cases (cutting forces and torques) for force targets and the `task` measure.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
}

impl Default for Mechanics {
    fn default() -> Self {
        Mechanics {
            units: default_units(),
            mu: 0.0,
            part_mu: 0.0,
            cone_points: DEFAULT_CONE_POINTS,
            cone_approx: ConeApprox::default(),
            force_model: ForceModelName::Sum,
            measure: MeasureName::Ball,
            gravity: true,
            density: DEFAULT_DENSITY,
            loads: Vec::new(),
        }
    }
}

/// `[[mechanics.loads]]`: one load case on one part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Name of the load case (unique), e.g. `face-milling`.
    pub name: String,
    /// The part the load acts on (default: the first part).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<BodyRef>,
    /// Force in newtons, assembly frame (default 0).
    #[serde(default)]
    pub force: [f64; 3],
    /// Torque in newton-metres, assembly frame, about `point` (default 0).
    #[serde(default)]
    pub torque: [f64; 3],
    /// Where the force acts, assembly frame, job units (default: the part's torque reference).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 3]>,
    /// Add the weight of every part to this load case (default true).
    #[serde(default = "default_true")]
    pub gravity: bool,
}

/// What to optimize.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum GoalKind {
    /// The fewest (cheapest) elements reaching `quality`.
    #[default]
    MinCover,
    /// The best quality with `elements` elements.
    MaxScale,
}

/// `[goal]`: min-cover with a quality target, or max-scale with an element count.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// `min-cover` (default) or `max-scale`.
    #[serde(default)]
    pub kind: GoalKind,
    /// `min-cover`: the quality target ρ₀ in (0, 1] (default 0.05).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quality: Option<f64>,
    /// `max-scale`: the number of elements (required, ≥ 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elements: Option<usize>,
    /// Seed of the randomized algorithms (default 0; `plan --seed` overrides).
    #[serde(default)]
    pub seed: u64,
}

impl Goal {
    /// The quality target of a `min-cover` goal (default [`DEFAULT_QUALITY`]).
    pub fn quality(&self) -> f64 {
        self.quality.unwrap_or(DEFAULT_QUALITY)
    }
}

/// How the resting orientation is fixed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum RestingFace {
    /// Index into the stable resting faces, most stable first.
    Index(usize),
    /// The direction, in the part's frame, that points down onto the table (a unit vector).
    Down([f64; 3]),
}

fn default_rotation_step() -> f64 {
    DEFAULT_ROTATION_STEP_DEG
}
fn default_translation_samples() -> usize {
    DEFAULT_TRANSLATION_SAMPLES
}

/// `[placement]`: the search over positions on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Rotation step about the vertical axis, degrees (default 15).
    #[serde(default = "default_rotation_step")]
    pub rotation_step: f64,
    /// Fix the resting face (default: try every stable one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resting_face: Option<RestingFace>,
    /// Translation samples per lattice cell along each axis (default 4).
    #[serde(default = "default_translation_samples")]
    pub translation_samples: usize,
}

impl Default for Placement {
    fn default() -> Self {
        Placement {
            rotation_step: DEFAULT_ROTATION_STEP_DEG,
            resting_face: None,
            translation_samples: DEFAULT_TRANSLATION_SAMPLES,
        }
    }
}

/// What the layout's locators must achieve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum LocatingMode {
    /// Locators (frictionless) fix every part's position — full rank of the locator
    /// Jacobian — locators and clamp pushes are in frictionless form closure, and each
    /// clamp is balanced by the locators and presses over support.
    #[default]
    Deterministic,
    /// Only closure with the job's friction (the thesis's notion; the locating figures are
    /// still reported).
    Closure,
}

/// Default safety factor on the process loads when sizing the clamp forces.
pub const DEFAULT_SAFETY_FACTOR: f64 = 2.0;

fn default_safety_factor() -> f64 {
    DEFAULT_SAFETY_FACTOR
}
fn default_loading_direction() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// `[fixturing]`: locating, loading and holding settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Fixturing {
    /// `deterministic` (default) or `closure`.
    #[serde(default)]
    pub locating: LocatingMode,
    /// The direction, table frame, along which the parts leave the fixture with the clamps
    /// released (a unit vector; default `[0, 0, 1]`, straight up).
    #[serde(default = "default_loading_direction")]
    pub loading_direction: [f64; 3],
    /// Factor on every process load when the clamp forces are sized (default 2).
    #[serde(default = "default_safety_factor")]
    pub safety_factor: f64,
}

impl Default for Fixturing {
    fn default() -> Self {
        Fixturing {
            locating: LocatingMode::Deterministic,
            loading_direction: default_loading_direction(),
            safety_factor: DEFAULT_SAFETY_FACTOR,
        }
    }
}

/// The kind of a critical feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum FeatureKind {
    /// A point (default).
    #[default]
    Point,
    /// A face, by a point on it (its error is the point's displacement).
    Face,
    /// A hole, by a point on its axis.
    Hole,
}

/// `[[features]]`: a critical feature of a part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Name (unique), e.g. `bore-A`.
    pub name: String,
    /// The part (default: the first part).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<BodyRef>,
    /// `point` (default), `face` or `hole`.
    #[serde(default)]
    pub kind: FeatureKind,
    /// The feature's point (a face's centre, a point on a hole's axis), assembly frame,
    /// job units.
    pub point: [f64; 3],
    /// Its positional tolerance, job units (reported beside the error; optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

fn default_tool_axis() -> [f64; 3] {
    [0.0, 0.0, -1.0]
}

/// `[[machining]]`: one machining operation and the room its tool needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MachiningSpec {
    /// Name (unique), e.g. `mill-top`.
    pub name: String,
    /// The part machined (default: the first part).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<BodyRef>,
    /// The machined region as a box `[min, max]`, assembly frame, job units (a face: a box
    /// of no thickness on it).
    pub region: [[f64; 3]; 2],
    /// The tool's axis, table frame, pointing from the spindle to the part (a unit vector;
    /// default `[0, 0, -1]`, a vertical mill).
    #[serde(default = "default_tool_axis")]
    pub tool_axis: [f64; 3],
    /// Tool diameter, job units.
    pub tool_diameter: f64,
    /// Tool length out of the holder, job units (default: the holder is not modelled —
    /// the tool's diameter is kept clear all the way up).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool_length: Option<f64>,
    /// Holder (and spindle nose) diameter, job units (needs `tool_length`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holder_diameter: Option<f64>,
    /// Extra room around the tool and the holder, job units (default 2 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<f64>,
}

/// Turning direction of the gripper's search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Counter-clockwise (default).
    #[default]
    Ccw,
    /// Clockwise.
    Cw,
}

/// `[gripper]`: the parallel-jaw gripper in the spindle (chapters 5 and 6).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperSpec {
    /// The part to pick (default: the first part).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<BodyRef>,
    /// Largest jaw opening, job units (default: 1.5 × the part's largest width at the jaw
    /// height, and at least that width plus both jaws' beams and 2 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jaw_max_width: Option<f64>,
    /// Distance D between the two light beams of a jaw, job units (default 0.8 mm, the
    /// thesis's gripper; D12 = 2D is the height of the valley the search ends in).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beam_spacing: Option<f64>,
    /// Starting orientation of the jaws, degrees (default 0).
    #[serde(default)]
    pub theta0: f64,
    /// Turning direction: `ccw` (default) or `cw`.
    #[serde(default)]
    pub direction: Direction,
    /// Height above the table for rapid moves, job units (default: 20 mm above the part's
    /// top with the part held, i.e. part height + jaw height above its bottom + 20 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safe_height: Option<f64>,
    /// Height of the jaws (the beams' plane) above the table while gripping, job units: the
    /// part is gripped at its cross-section there (default: the middle of the part's height
    /// as it rests in the layout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jaw_height: Option<f64>,
    /// Where the part waits to be picked: the table X/Y of its origin, job units, resting
    /// as in the layout but with its axes parallel to the table's (default `[0, 0]`, the
    /// table frame's origin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pick: Option<[f64; 2]>,
    /// Overrides of the controller I/O map: signal name → pin number (see `formats/program.md`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub io: BTreeMap<String, u32>,
}

/// A file `plan` can write.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, JsonSchema,
)]
pub enum OutputFile {
    /// The layout document.
    #[serde(rename = "layout.json")]
    LayoutJson,
    /// The top-view drawing.
    #[serde(rename = "layout.svg")]
    LayoutSvg,
    /// The USD scene.
    #[serde(rename = "layout.usda")]
    LayoutUsda,
    /// The gripper program (needs `[gripper]`).
    #[serde(rename = "program.ngc")]
    ProgramNgc,
    /// The review report.
    #[serde(rename = "report.html")]
    ReportHtml,
}

impl OutputFile {
    /// Every output, in the order they are written.
    pub const ALL: [OutputFile; 5] = [
        OutputFile::LayoutJson,
        OutputFile::LayoutSvg,
        OutputFile::LayoutUsda,
        OutputFile::ProgramNgc,
        OutputFile::ReportHtml,
    ];

    /// The file name.
    pub fn file_name(self) -> &'static str {
        match self {
            OutputFile::LayoutJson => "layout.json",
            OutputFile::LayoutSvg => "layout.svg",
            OutputFile::LayoutUsda => "layout.usda",
            OutputFile::ProgramNgc => "program.ngc",
            OutputFile::ReportHtml => "report.html",
        }
    }
}

/// `[outputs]`: which files to write, and where.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Outputs {
    /// The files (default: all of them; `program.ngc` only with a `[gripper]` section).
    /// `layout.json` is always written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub files: Option<Vec<OutputFile>>,
    /// Output folder relative to the job file (default `out`; `plan -o` overrides).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<String>,
}

impl JobDoc {
    /// Reads a job from TOML text and checks it completely (syntax, schema and meaning);
    /// `file` names it in errors and its folder anchors relative paths. Every problem is
    /// reported at once ([`Error::Invalid`]); an unknown `format` or a syntax error is an
    /// [`Error::Input`] with its place.
    pub fn from_str(text: &str, file: &Path) -> Result<Self> {
        let (doc, problems) = Self::check_text(text, file);
        if let (Some(doc), true) = (doc, problems.is_empty()) {
            return Ok(doc);
        }
        if problems.len() == 1 {
            let p = &problems[0];
            if p.place == "format" || p.place.starts_with("line ") {
                return Err(Error::input(file, p.place.clone(), p.message.clone()));
            }
        }
        Err(Error::Invalid {
            file: file.display().to_string(),
            problems,
        })
    }

    /// Reads and checks a job file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = common::read_text(path)?;
        Self::from_str(&text, path)
    }

    /// The job as TOML text (reads back to an equal document).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|e| Error::numeric("JobDoc::to_toml", e.to_string()))
    }

    /// Parses and checks `text` without failing: the document (when its schema could be
    /// read at all) and every problem found — syntax (with line and column), schema
    /// (unknown keys, wrong types, with the field path and line), and meaning (ranges,
    /// finite numbers, unit normals, references, files that must exist, the kit name).
    pub fn check_text(text: &str, file: &Path) -> (Option<JobDoc>, Vec<Problem>) {
        let dir = file.parent().map(Path::to_path_buf);
        let mut problems = Problems::new();
        let root = match DeTable::parse(text) {
            Ok(t) => t,
            Err(e) => return (None, vec![common::toml_problem(&e, text)]),
        };
        match root.get_ref().get("format").map(|v| v.get_ref()) {
            Some(DeValue::String(s)) if s.as_ref() == JOB_FORMAT => {}
            Some(DeValue::String(s)) => {
                return (
                    None,
                    vec![Problem {
                        place: "format".into(),
                        message: format!(
                            "unknown format {:?}; this build reads {JOB_FORMAT:?}",
                            s.as_ref()
                        ),
                    }],
                )
            }
            Some(_) => problems.push("format", format!("must be the string {JOB_FORMAT:?}")),
            None => problems.push("format", format!("missing; write format = {JOB_FORMAT:?}")),
        }
        let mut root = root;
        if problems.has_at("format") {
            // Reported above; read the rest as a job of this version.
            let t = root.get_mut();
            t.remove("format");
            t.insert(
                Spanned::new(0..0, "format".into()),
                Spanned::new(0..0, DeValue::String(JOB_FORMAT.into())),
            );
        }
        let (doc, removed) = recovering_parse::<JobDoc>(text, root, &mut problems);
        if let Some(doc) = &doc {
            let sem = doc.problems(dir.as_deref());
            for p in sem {
                if !removed.iter().any(|r| under(&p.place, r)) {
                    problems.0.push(p);
                }
            }
        }
        (doc, problems.0)
    }

    /// Every problem with the meaning of a parsed job. `dir` is the job's folder: when
    /// given, part files, package paths and the kit name are checked on disk.
    pub fn problems(&self, dir: Option<&Path>) -> Vec<Problem> {
        let mut p = Problems::new();
        if self.format != JOB_FORMAT {
            p.push(
                "format",
                format!(
                    "unknown format {:?}; this build reads {JOB_FORMAT:?}",
                    self.format
                ),
            );
        }
        let planar = self.space() == Space::Planar;
        if let Some(t) = self.job.thickness {
            p.positive("job.thickness", t);
            p.in_range("job.thickness", t, 0.0, MAX_ABS_COORDINATE);
        }
        if self.parts.is_empty() {
            p.push(
                "parts",
                "no parts: give at least one [[parts]] with id and source",
            );
        }
        let mut ids: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, part) in self.parts.iter().enumerate() {
            let at = format!("parts[{i}]");
            if part.id.trim().is_empty() {
                p.push(format!("{at}.id"), "is empty");
            } else if let Some(j) = ids.insert(&part.id, i) {
                p.push(
                    format!("{at}.id"),
                    format!(
                        "{:?} is also the id of parts[{j}]; ids must be unique",
                        part.id
                    ),
                );
            }
            if let Some(pose) = &part.pose {
                p.bounded_vec(&format!("{at}.pose.xyz"), &pose.xyz, MAX_ABS_COORDINATE);
                p.bounded_vec(&format!("{at}.pose.rpy"), &pose.rpy, MAX_ABS_ANGLE_DEG);
            }
            if let Some(m) = part.mass {
                p.positive(&format!("{at}.mass"), m);
                p.in_range(&format!("{at}.mass"), m, 0.0, MAX_MASS_KG);
            }
            if let Some(t) = part.step_tolerance {
                p.positive(&format!("{at}.step_tolerance"), t);
            }
            if let Some(n) = part.step_max_triangles {
                if n == 0 {
                    p.push(format!("{at}.step_max_triangles"), "is 0; give at least 1");
                }
                p.at_most(
                    &format!("{at}.step_max_triangles"),
                    n,
                    crate::limits::MAX_STEP_TRIANGLES,
                );
            }
            if let Some(t) = part.step_time_limit {
                p.positive(&format!("{at}.step_time_limit"), t);
                p.in_range(
                    &format!("{at}.step_time_limit"),
                    t,
                    0.0,
                    crate::limits::MAX_STEP_TIME_LIMIT_S,
                );
            }
            let ext = Path::new(&part.source)
                .extension()
                .map(|e| e.to_string_lossy().to_lowercase())
                .unwrap_or_default();
            let kinds: &[&str] = if planar {
                &["json", "dxf"]
            } else {
                &["step", "stp", "stl", "obj", "urdf", "gltf", "glb"]
            };
            if part.source.trim().is_empty() {
                p.push(format!("{at}.source"), "is empty: name the part file");
            } else if !kinds.contains(&ext.as_str()) {
                p.push(
                    format!("{at}.source"),
                    format!(
                        "{:?}: a {} job reads {} files",
                        part.source,
                        if planar { "planar" } else { "spatial" },
                        kinds.join(", ")
                    ),
                );
            } else if let Some(d) = dir {
                let path = d.join(&part.source);
                if !path.is_file() {
                    p.push(
                        format!("{at}.source"),
                        format!(
                            "file {} does not exist (paths are relative to the job file)",
                            path.display()
                        ),
                    );
                }
            }
            for (name, folder) in &part.package_path {
                if let Some(d) = dir {
                    let path = d.join(folder);
                    if !path.is_dir() {
                        p.push(
                            format!("{at}.package_path.{name}"),
                            format!("folder {} does not exist", path.display()),
                        );
                    }
                }
            }
        }
        // Body references: part ids or indices (indices are checked against the number of
        // parts only when no part is a URDF, whose links may add bodies).
        let may_have_more_bodies = self
            .parts
            .iter()
            .any(|q| q.source.to_lowercase().ends_with(".urdf"));
        let check_ref = |p: &mut Problems, place: String, r: &BodyRef| match r {
            BodyRef::Id(s) => {
                if !ids.contains_key(s.as_str()) {
                    p.push(place, format!("no part has id {s:?}"));
                }
            }
            BodyRef::Index(i) => {
                if !may_have_more_bodies && *i >= self.parts.len() {
                    p.push(
                        place,
                        format!(
                            "body {i} out of range (there are {} parts)",
                            self.parts.len()
                        ),
                    );
                }
            }
        };
        if let Some(t) = self.assembly.tolerance {
            p.positive("assembly.tolerance", t);
            p.in_range("assembly.tolerance", t, 0.0, MAX_ABS_COORDINATE);
        }
        if let ContactsSpec::Listed(cs) = &self.assembly.contacts {
            for (i, c) in cs.iter().enumerate() {
                let at = format!("assembly.contacts[{i}]");
                check_ref(&mut p, format!("{at}.bodies[0]"), &c.bodies[0]);
                check_ref(&mut p, format!("{at}.bodies[1]"), &c.bodies[1]);
                if c.bodies[0] == c.bodies[1] {
                    p.push(format!("{at}.bodies"), "names the same body twice");
                }
                p.bounded_vec(&format!("{at}.point"), &c.point, MAX_ABS_COORDINATE);
                p.unit_vec(&format!("{at}.normal"), &c.normal, 3);
                if let Some(mu) = c.mu {
                    p.in_range(&format!("{at}.mu"), mu, 0.0, MAX_MU);
                    if c.model == Some(ModelName::Frictionless) && mu != 0.0 {
                        p.push(
                            format!("{at}.mu"),
                            "given for a frictionless contact; use model \"coulomb\"",
                        );
                    }
                }
            }
        }
        if let Some([x, y]) = self.table.extent {
            if x == 0 || y == 0 {
                p.push(
                    "table.extent",
                    "an empty lattice: give at least one bore each way",
                );
            }
            for (k, n) in [x, y].into_iter().enumerate() {
                p.at_most(
                    &format!("table.extent[{k}]"),
                    n as usize,
                    MAX_TABLE_EXTENT as usize,
                );
            }
        }
        match &self.kit {
            KitRef::Name(name) => {
                if name.trim().is_empty() {
                    p.push("kit", "is empty: name a kit from fixtures-lib/");
                } else if let Some(d) = dir {
                    if let Err(e) = super::kit::find_kit(name, Some(d)) {
                        // The job's own folder is searched too: leave out TOML files
                        // there that are not kits (the job itself).
                        let known: Vec<String> = super::kit::library_kits(Some(d))
                            .into_iter()
                            .filter(|k| {
                                let f = d.join(format!("{k}.toml"));
                                !f.is_file() || super::kit::KitDoc::read(&f).is_ok()
                            })
                            .collect();
                        let msg = match e {
                            Error::Invalid { problems, .. } => format!(
                                "kit {name:?} was found but has {} problem(s); run `clampwise validate` on it",
                                problems.len()
                            ),
                            Error::Input(ie) if ie.place == "kit" => format!(
                                "unknown kit {name:?}; known kits: {}",
                                if known.is_empty() { "(none found)".to_string() } else { known.join(", ") }
                            ),
                            other => format!("kit {name:?}: {other}"),
                        };
                        p.push("kit", msg);
                    }
                }
            }
            KitRef::Inline(k) => p.extend_prefixed("kit", k.problems()),
        }
        let m = &self.mechanics;
        p.in_range("mechanics.mu", m.mu, 0.0, MAX_MU);
        p.in_range("mechanics.part_mu", m.part_mu, 0.0, MAX_MU);
        p.at_most("mechanics.cone_points", m.cone_points, MAX_CONE_POINTS);
        let min_cone = if planar { 2 } else { 3 };
        if m.cone_points < min_cone {
            p.push(
                "mechanics.cone_points",
                format!("is {}; at least {min_cone} are needed", m.cone_points),
            );
        }
        p.positive("mechanics.density", m.density);
        p.in_range("mechanics.density", m.density, 0.0, MAX_DENSITY);
        if m.measure == MeasureName::Task && m.loads.is_empty() && !m.gravity {
            p.push(
                "mechanics.measure",
                "\"task\" needs load cases: add [[mechanics.loads]] or gravity = true",
            );
        }
        let mut names: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, l) in m.loads.iter().enumerate() {
            let at = format!("mechanics.loads[{i}]");
            if l.name.trim().is_empty() {
                p.push(format!("{at}.name"), "is empty");
            } else if l.name == "gravity" && m.gravity {
                p.push(
                    format!("{at}.name"),
                    "\"gravity\" is the automatic load case; choose another name",
                );
            } else if let Some(j) = names.insert(&l.name, i) {
                p.push(
                    format!("{at}.name"),
                    format!("{:?} is also the name of mechanics.loads[{j}]", l.name),
                );
            }
            if let Some(r) = &l.part {
                check_ref(&mut p, format!("{at}.part"), r);
            }
            p.bounded_vec(&format!("{at}.force"), &l.force, MAX_ABS_LOAD);
            p.bounded_vec(&format!("{at}.torque"), &l.torque, MAX_ABS_LOAD);
            if let Some(pt) = &l.point {
                p.bounded_vec(&format!("{at}.point"), pt, MAX_ABS_COORDINATE);
            }
        }
        let fx = &self.fixturing;
        p.unit_vec("fixturing.loading_direction", &fx.loading_direction, 3);
        if !(fx.safety_factor.is_finite() && (1.0..=100.0).contains(&fx.safety_factor)) {
            p.push(
                "fixturing.safety_factor",
                format!("is {}; it must be in [1, 100]", fx.safety_factor),
            );
        }
        let mut fnames: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, f) in self.features.iter().enumerate() {
            let at = format!("features[{i}]");
            if f.name.trim().is_empty() {
                p.push(format!("{at}.name"), "is empty");
            } else if let Some(j) = fnames.insert(&f.name, i) {
                p.push(
                    format!("{at}.name"),
                    format!("{:?} is also the name of features[{j}]", f.name),
                );
            }
            if let Some(r) = &f.part {
                check_ref(&mut p, format!("{at}.part"), r);
            }
            p.finite_vec(&format!("{at}.point"), &f.point, None);
            if let Some(t) = f.tolerance {
                p.positive(&format!("{at}.tolerance"), t);
            }
        }
        if self.features.len() > MAX_FEATURES {
            p.push(
                "features",
                format!(
                    "{} features; at most {MAX_FEATURES} are evaluated",
                    self.features.len()
                ),
            );
        }
        let mut mnames: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, op) in self.machining.iter().enumerate() {
            let at = format!("machining[{i}]");
            if op.name.trim().is_empty() {
                p.push(format!("{at}.name"), "is empty");
            } else if let Some(j) = mnames.insert(&op.name, i) {
                p.push(
                    format!("{at}.name"),
                    format!("{:?} is also the name of machining[{j}]", op.name),
                );
            }
            if let Some(r) = &op.part {
                check_ref(&mut p, format!("{at}.part"), r);
            }
            p.finite_vec(&format!("{at}.region[0]"), &op.region[0], None);
            p.finite_vec(&format!("{at}.region[1]"), &op.region[1], None);
            if (0..3).any(|k| op.region[0][k] > op.region[1][k]) {
                p.push(
                    format!("{at}.region"),
                    "min must not exceed max on any axis: write [[min x, y, z], [max x, y, z]]",
                );
            }
            p.unit_vec(&format!("{at}.tool_axis"), &op.tool_axis, 3);
            p.positive(&format!("{at}.tool_diameter"), op.tool_diameter);
            if let Some(l) = op.tool_length {
                p.positive(&format!("{at}.tool_length"), l);
            }
            if let Some(d) = op.holder_diameter {
                p.positive(&format!("{at}.holder_diameter"), d);
                if op.tool_length.is_none() {
                    p.push(
                        format!("{at}.holder_diameter"),
                        "needs tool_length (where the holder starts)",
                    );
                }
            }
            if let Some(c) = op.clearance {
                p.non_negative(&format!("{at}.clearance"), c);
            }
        }
        if self.machining.len() > MAX_MACHINING {
            p.push(
                "machining",
                format!(
                    "{} operations; at most {MAX_MACHINING} are allowed",
                    self.machining.len()
                ),
            );
        }
        let g = &self.goal;
        match g.kind {
            GoalKind::MinCover => {
                if let Some(q) = g.quality {
                    if !(q > 0.0 && q <= 1.0) {
                        p.push("goal.quality", format!("is {q}; it must be in (0, 1]"));
                    }
                }
                if g.elements.is_some() {
                    p.push(
                        "goal.elements",
                        "is for kind = \"max-scale\"; min-cover takes quality",
                    );
                }
            }
            GoalKind::MaxScale => {
                match g.elements {
                    None => p.push(
                        "goal.elements",
                        "missing: kind = \"max-scale\" needs the number of elements",
                    ),
                    Some(0) => p.push("goal.elements", "is 0; it must be ≥ 1"),
                    Some(n) => p.at_most("goal.elements", n, MAX_ELEMENTS),
                }
                if g.quality.is_some() {
                    p.push(
                        "goal.quality",
                        "is for kind = \"min-cover\"; max-scale takes elements",
                    );
                }
            }
        }
        let pl = &self.placement;
        p.in_range(
            "placement.rotation_step",
            pl.rotation_step,
            MIN_ROTATION_STEP_DEG,
            360.0,
        );
        if pl.translation_samples == 0 {
            p.push("placement.translation_samples", "is 0; it must be ≥ 1");
        }
        p.at_most(
            "placement.translation_samples",
            pl.translation_samples,
            MAX_TRANSLATION_SAMPLES,
        );
        if let Some(RestingFace::Down(v)) = &pl.resting_face {
            p.unit_vec("placement.resting_face", v, 3);
        }
        if let Some(gr) = &self.gripper {
            if let Some(r) = &gr.part {
                check_ref(&mut p, "gripper.part".into(), r);
            }
            for (name, v) in [
                ("jaw_max_width", gr.jaw_max_width),
                ("beam_spacing", gr.beam_spacing),
                ("safe_height", gr.safe_height),
                ("jaw_height", gr.jaw_height),
            ] {
                if let Some(x) = v {
                    p.positive(&format!("gripper.{name}"), x);
                    // Gripper lengths are job units; the bounds are millimetres.
                    let mm = x * self.metres_per_unit() * 1000.0;
                    let lo = if name == "beam_spacing" {
                        MIN_BEAM_SPACING_MM
                    } else {
                        0.0
                    };
                    if x.is_finite() && x > 0.0 && !(lo..=MAX_GRIPPER_LENGTH_MM).contains(&mm) {
                        p.push(
                            format!("gripper.{name}"),
                            format!(
                                "is {} ({} mm); it must be in [{lo}, {MAX_GRIPPER_LENGTH_MM}] mm {LIMITS_HINT}",
                                num(x),
                                num(mm)
                            ),
                        );
                    }
                }
            }
            if let (Some(w), Some(b)) = (gr.jaw_max_width, gr.beam_spacing) {
                if b >= w {
                    p.push(
                        "gripper.beam_spacing",
                        format!("is {b}, not smaller than the jaw opening {w}"),
                    );
                }
            }
            p.in_range(
                "gripper.theta0",
                gr.theta0,
                -MAX_ABS_ANGLE_DEG,
                MAX_ABS_ANGLE_DEG,
            );
            if let Some(xy) = &gr.pick {
                p.bounded_vec("gripper.pick", xy, MAX_ABS_COORDINATE);
            }
        }
        if let Some(files) = &self.outputs.files {
            if files.contains(&OutputFile::ProgramNgc) && self.gripper.is_none() {
                p.push("outputs.files", "program.ngc needs a [gripper] section");
            }
        }
        p.0
    }

    /// Planar or spatial (default spatial).
    pub fn space(&self) -> Space {
        self.job.space.unwrap_or(Space::Spatial)
    }

    /// Metres per job unit.
    pub fn metres_per_unit(&self) -> f64 {
        self.mechanics.units.metres()
    }

    /// The part–part contact tolerance in metres.
    pub fn contact_tolerance_m(&self) -> f64 {
        self.assembly
            .tolerance
            .map(|t| t * self.metres_per_unit())
            .unwrap_or(DEFAULT_CONTACT_TOLERANCE_M)
    }

    /// The name of the job: `[job] name`, else the job file's folder name, else its stem.
    pub fn name(&self, file: &Path) -> String {
        if let Some(n) = &self.job.name {
            return n.clone();
        }
        let stem = file.file_stem().map(|s| s.to_string_lossy().into_owned());
        let folder = file
            .parent()
            .and_then(|d| d.file_name())
            .map(|s| s.to_string_lossy().into_owned());
        match (stem.as_deref(), folder) {
            (Some("job"), Some(f)) => f,
            (Some(s), _) => s.to_string(),
            (None, Some(f)) => f,
            (None, None) => "job".into(),
        }
    }

    /// The file of part `i`, resolved against the job's folder.
    pub fn part_path(&self, i: usize, file: &Path) -> Option<PathBuf> {
        let dir = file.parent().unwrap_or(Path::new("."));
        self.parts.get(i).map(|p| dir.join(&p.source))
    }

    /// Index of the part a reference names (ids and indices into `parts`).
    pub fn part_index(&self, r: &BodyRef) -> Option<usize> {
        match r {
            BodyRef::Index(i) => Some(*i),
            BodyRef::Id(s) => self.parts.iter().position(|p| &p.id == s),
        }
    }

    /// The files to write (with the defaults applied; `layout.json` always first).
    pub fn output_files(&self) -> Vec<OutputFile> {
        let mut v: Vec<OutputFile> = match &self.outputs.files {
            Some(f) => f.clone(),
            None => OutputFile::ALL
                .into_iter()
                .filter(|f| *f != OutputFile::ProgramNgc || self.gripper.is_some())
                .collect(),
        };
        v.push(OutputFile::LayoutJson);
        v.sort();
        v.dedup();
        v
    }

    /// The kit: read from the library (or a path, or inline), with the job's table
    /// override applied. Returns the kit file when it came from one.
    pub fn load_kit(&self, file: &Path) -> Result<(Option<PathBuf>, KitDoc)> {
        let dir = file.parent();
        let (path, mut kit) = match &self.kit {
            KitRef::Name(n) => {
                let (p, k) = super::kit::find_kit(n, dir)?;
                (Some(p), k)
            }
            KitRef::Inline(k) => (None, (**k).clone()),
        };
        if let Some(e) = self.table.extent {
            kit.table.extent = e;
        }
        Ok((path, kit))
    }
}

/// True when `place` is `root` or inside it.
fn under(place: &str, root: &str) -> bool {
    root.is_empty()
        || place == root
        || place.starts_with(&format!("{root}."))
        || place.starts_with(&format!("{root}["))
}

/// Deserializes `T` from a parsed TOML document, collecting every schema error instead of
/// stopping at the first: after each error the innermost key at the error's place is taken
/// out of the tree and the rest is read again (errors that follow only from a removal are
/// not reported). Returns the document read from what remained, and the removed places.
pub fn recovering_parse<T: serde::de::DeserializeOwned>(
    text: &str,
    mut root: Spanned<DeTable<'_>>,
    problems: &mut Problems,
) -> (Option<T>, Vec<String>) {
    let mut removed: Vec<String> = Vec::new();
    // Array elements that miss a required field get a placeholder `""` for it, so that the
    // other elements (and the rest of the document) are still read; (array key, field path).
    let mut placeholders: Vec<(String, String)> = Vec::new();
    // Each round removes a key or adds a new placeholder, so the rounds are bounded.
    for _ in 0..10_000 {
        let de = toml::de::Deserializer::from(root.clone());
        let e = match T::deserialize(de) {
            Ok(v) => return (Some(v), removed),
            Err(e) => e,
        };
        let p = common::toml_problem(&e, text);
        if !placeholders.is_empty() && e.message().contains("invalid type: string \"\"") {
            // A placeholder does not fit its field: take out the arrays that hold one.
            let mut any = false;
            for (array, _) in std::mem::take(&mut placeholders) {
                if remove_path(root.get_mut(), &array) {
                    removed.push(array);
                    any = true;
                }
            }
            if any {
                continue;
            }
            return (None, removed);
        }
        let path = match e.span() {
            Some(s) => common::toml_path_at(text, s.start).unwrap_or_default(),
            None => String::new(),
        };
        let follows_removal = removed.iter().any(|r| under(r, &path));
        if !follows_removal {
            problems.0.push(Problem {
                place: if p.place.is_empty() {
                    path.clone()
                } else {
                    p.place
                },
                message: rewrite_message(&p.message),
            });
        }
        if let (true, Some(field)) = (path.ends_with(']'), missing_field(e.message())) {
            let at = format!("{path}.{field}");
            if !placeholders.iter().any(|(_, f)| *f == at) {
                if let Some(t) = table_at_mut(root.get_mut(), &path) {
                    let span = 0..0;
                    t.insert(
                        Spanned::new(span.clone(), field.clone().into()),
                        Spanned::new(span, DeValue::String("".into())),
                    );
                    let array = path[..path.rfind('[').unwrap_or(0)].to_string();
                    placeholders.push((array, at.clone()));
                    removed.push(at);
                    continue;
                }
            }
        }
        if path.is_empty() || !remove_path(root.get_mut(), &path) {
            return (None, removed);
        }
        removed.push(path);
    }
    (None, removed)
}

/// The field a serde "missing field `x`" message names.
fn missing_field(message: &str) -> Option<String> {
    let rest = message.split("missing field `").nth(1)?;
    Some(rest.split('`').next()?.to_string())
}

/// The table at `path` (which may end with an array index).
fn table_at_mut<'a, 'i>(root: &'a mut DeTable<'i>, path: &str) -> Option<&'a mut DeTable<'i>> {
    let mut table: &mut DeTable<'i> = root;
    let steps = path_steps(path);
    let mut i = 0;
    while i < steps.len() {
        let Step::Key(k) = &steps[i] else {
            return None;
        };
        let mut v = table.get_mut(k.as_str())?.get_mut();
        i += 1;
        while let Some(Step::Index(n)) = steps.get(i) {
            v = match v {
                DeValue::Array(a) => a.get_mut(*n)?.get_mut(),
                _ => return None,
            };
            i += 1;
        }
        table = match v {
            DeValue::Table(t) => t,
            _ => return None,
        };
    }
    Some(table)
}

/// Clearer words for serde's messages about untagged enums.
fn rewrite_message(m: &str) -> String {
    let table = [
        (
            "untagged enum KitRef",
            "expected a kit name or an inline [kit] table",
        ),
        (
            "untagged enum ContactsSpec",
            "expected \"auto\", \"none\" or a list of [[assembly.contacts]]",
        ),
        (
            "untagged enum BodyRef",
            "expected a part id (string) or a body index",
        ),
        (
            "untagged enum RestingFace",
            "expected a face index or a down direction [x, y, z]",
        ),
    ];
    for (k, v) in table {
        if m.contains(k) {
            return match m.rfind(" (line ") {
                Some(i) => format!("{v}{}", &m[i..]),
                None => v.to_string(),
            };
        }
    }
    m.to_string()
}

/// Parses a path `a.b[1].c` into its steps.
fn path_steps(path: &str) -> Vec<Step> {
    let mut out = Vec::new();
    for seg in path.split('.') {
        let (name, rest) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        if !name.is_empty() {
            out.push(Step::Key(name.to_string()));
        }
        for idx in rest.split('[').filter(|s| !s.is_empty()) {
            if let Ok(i) = idx.trim_end_matches(']').parse() {
                out.push(Step::Index(i));
            }
        }
    }
    out
}

enum Step {
    Key(String),
    Index(usize),
}

/// Removes the innermost key of `path` (array elements are never removed, so indices of
/// the other elements stay right). False when nothing could be removed.
fn remove_path(root: &mut DeTable<'_>, path: &str) -> bool {
    let steps = path_steps(path);
    let Some(last_key) = steps.iter().rposition(|s| matches!(s, Step::Key(_))) else {
        return false;
    };
    let mut table: &mut DeTable<'_> = root;
    let mut i = 0;
    while i < last_key {
        let Step::Key(k) = &steps[i] else {
            return false;
        };
        let Some(mut v) = table.get_mut(k.as_str()).map(|v| v.get_mut()) else {
            return false;
        };
        i += 1;
        while let Some(Step::Index(n)) = steps.get(i).filter(|_| i < last_key) {
            v = match v {
                DeValue::Array(a) => match a.get_mut(*n) {
                    Some(x) => x.get_mut(),
                    None => return false,
                },
                _ => return false,
            };
            i += 1;
        }
        table = match v {
            DeValue::Table(t) => t,
            _ => return false,
        };
    }
    let Step::Key(k) = &steps[last_key] else {
        return false;
    };
    table.remove(k.as_str()).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
format = "clampwise.job/1"
kit = "system16-metric"
[[parts]]
id = "a"
source = "a.stl"
"#;

    #[test]
    fn minimal_job_reads_with_defaults() {
        let (doc, problems) = JobDoc::check_text(MINIMAL, Path::new("job.toml"));
        let doc = doc.unwrap();
        // no folder checks with a bare file name ("" parent): only the kit may be unknown
        assert!(
            problems
                .iter()
                .all(|p| p.place == "kit" || p.place == "parts[0].source"),
            "{problems:?}"
        );
        assert_eq!(doc.mechanics.units, LengthUnit::Millimetre);
        assert_eq!(doc.goal.quality(), DEFAULT_QUALITY);
        assert_eq!(doc.space(), Space::Spatial);
        assert_eq!(doc.problems(None), vec![]);
        assert_eq!(
            doc.output_files(),
            vec![
                OutputFile::LayoutJson,
                OutputFile::LayoutSvg,
                OutputFile::LayoutUsda,
                OutputFile::ReportHtml
            ]
        );
    }

    #[test]
    fn three_mistakes_are_all_reported() {
        let text = format!(
            "{MINIMAL}\n[mechanics]\nforce_model = \"biggest\"\nmu = -0.5\n[goal]\nquality = 2.0\n"
        );
        let (_, problems) = JobDoc::check_text(&text, Path::new("job.toml"));
        let places: Vec<&str> = problems.iter().map(|p| p.place.as_str()).collect();
        assert!(places.contains(&"mechanics.force_model"), "{problems:?}");
        assert!(places.contains(&"mechanics.mu"), "{problems:?}");
        assert!(places.contains(&"goal.quality"), "{problems:?}");
        let fm = problems
            .iter()
            .find(|p| p.place == "mechanics.force_model")
            .unwrap();
        assert!(fm.message.contains("line 9"), "{fm:?}");
    }

    #[test]
    fn unknown_keys_and_nan_have_paths() {
        let text =
            format!("{MINIMAL}pose = {{ xyz = [0, 0, 0], rpy = [0, 0, nan] }}\ncolour = \"red\"\n");
        let (_, problems) = JobDoc::check_text(&text, Path::new("job.toml"));
        let places: Vec<&str> = problems.iter().map(|p| p.place.as_str()).collect();
        assert!(places.contains(&"parts[0].colour"), "{problems:?}");
        assert!(places.contains(&"parts[0].pose.rpy[2]"), "{problems:?}");
        let nan = problems
            .iter()
            .find(|p| p.place == "parts[0].pose.rpy[2]")
            .unwrap();
        assert_eq!(nan.message, "not a number");
    }

    #[test]
    fn a_part_missing_its_source_does_not_hide_other_problems() {
        let text = "format = \"clampwise.job/1\"\nkit = \"k\"\n[[parts]]\nid = \"a\"\nsource = \"a.stl\"\n\
                    [[parts]]\nid = \"b\"\n[mechanics]\nmu = -1.0\n";
        let (doc, problems) = JobDoc::check_text(text, Path::new("job.toml"));
        assert!(doc.is_some());
        let places: Vec<&str> = problems.iter().map(|p| p.place.as_str()).collect();
        assert!(places.contains(&"parts[1]"), "{problems:?}");
        assert!(places.contains(&"mechanics.mu"), "{problems:?}");
        assert!(!places.contains(&"parts[1].source"), "{problems:?}");
        let missing = problems.iter().find(|p| p.place == "parts[1]").unwrap();
        assert!(
            missing.message.contains("missing field `source`"),
            "{missing:?}"
        );
    }

    #[test]
    fn a_missing_format_does_not_hide_other_problems() {
        let text = "kit = \"k\"\n[[parts]]\nid = \"a\"\nsource = \"a.stl\"\n[goal]\nquality = 0\n";
        let (_, problems) = JobDoc::check_text(text, Path::new("job.toml"));
        let places: Vec<&str> = problems.iter().map(|p| p.place.as_str()).collect();
        assert_eq!(
            places.iter().filter(|p| **p == "format").count(),
            1,
            "{problems:?}"
        );
        assert!(places.contains(&"goal.quality"), "{problems:?}");
    }

    #[test]
    fn unknown_format_names_the_supported_one() {
        let e =
            JobDoc::from_str("format = \"clampwise.job/7\"\n", Path::new("j.toml")).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("clampwise.job/1") && s.contains("format"), "{s}");
    }

    #[test]
    fn syntax_errors_have_line_and_column() {
        let e = JobDoc::from_str(
            "format = \"clampwise.job/1\"\nkit = = 3\n",
            Path::new("j.toml"),
        )
        .unwrap_err();
        let s = e.to_string();
        assert!(s.contains("line 2, column"), "{s}");
    }

    #[test]
    fn toml_loopback() {
        let text = r#"
format = "clampwise.job/1"
kit = "system16-metric"
[job]
name = "x"
[[parts]]
id = "a"
source = "a.stl"
pose = { xyz = [1.5, 0, 2], rpy = [0, 0, 90] }
[[parts]]
id = "b"
source = "b.stl"
[assembly]
tolerance = 0.1
[[assembly.contacts]]
bodies = ["a", 1]
point = [0, 0, 10]
normal = [0, 0, 1]
[mechanics]
mu = 0.3
measure = "ball-k"
[[mechanics.loads]]
name = "cut"
part = "b"
force = [0, -200, -50]
[goal]
kind = "max-scale"
elements = 6
seed = 7
[placement]
resting_face = [0, 0, -1]
[gripper]
part = "a"
jaw_max_width = 80
io = { close = 3 }
[outputs]
files = ["layout.json", "program.ngc"]
"#;
        let (doc, problems) = JobDoc::check_text(text, Path::new("job.toml"));
        let doc = doc.unwrap();
        let problems: Vec<_> = problems.into_iter().filter(|p| p.place != "kit").collect();
        assert!(
            problems.iter().all(|p| p.place.ends_with(".source")),
            "{problems:?}"
        );
        let back = toml::from_str::<JobDoc>(&doc.to_toml().unwrap()).unwrap();
        assert_eq!(doc, back);
        assert_eq!(doc.part_index(&BodyRef::Id("b".into())), Some(1));
    }
}
