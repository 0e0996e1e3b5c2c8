//! The one engine behind every "largest λ with λ·L ⊆ P" measure: an expanding polytope
//! over support points of `P` (the EPA of GJK-based collision detection; Zheng 2013).
//!
//! ## The support set
//! [`SupportSet`] holds groups of points `G_1, …, G_m` in ℝ^d and stands for
//! `P = ⊕_j conv({0} ∪ G_j)`. Its support function is
//! `h_P(u) = Σ_j max(0, max_{w ∈ G_j} u·w)`, and the arg max is the sum of the chosen
//! points (a group whose maximum is ≤ 0 contributes the origin). One group is the `sum`
//! model (and a plain point set); one group per contact is `max`; one group per group of
//! contacts is `groups`. The Minkowski sum is never built.
//!
//! ## The iteration
//! 1. *Initial simplex*: support queries along directions orthogonal to the affine hull of
//!    the points found so far give `d + 1` affinely independent points of `P`. If in some
//!    direction `u` both `h_P(u)` and `h_P(−u)` stay on that hull, `P` is flat: no closure.
//! 2. *Enclose the origin*: while some facet of `Q` (the hull of the points found) has
//!    offset `b ≤ INTERIOR_MARGIN·s`, query the support point in its normal direction `a`; if
//!    `h_P(a) ≤ 2·INTERIOR_MARGIN·s`, the origin is not in the interior of `P` and `a` is the
//!    separating direction; otherwise insert the point (beneath–beyond).
//! 3. *Expand*: pop the facet `(a, b)` with the smallest key `b / h_L(a)` from a heap; this
//!    key is the lower bound. Query `s` with `a·s = h_P(a)`; `h_P(a)/h_L(a)` is an upper
//!    bound (kept as the minimum over all queries). Stop when `h_P(a) − b ≤ FACET_EPS·s`
//!    (the facet is *confirmed*: a facet of `P`), or the relative gap reaches the
//!    tolerance, or, when a threshold is given, `lower ≥ ρ₀` (reached) or `upper < ρ₀`
//!    (proven below it by the best queried halfspace). The points used by the vertices of
//!    the final surface are the lower bound's certificate (`EngineResult::support`).
//!    Otherwise insert `s`: the
//!    facets it sees (flood fill from the popped facet over neighbours, `a·s − b >
//!    FACET_EPS·s`) are removed, the horizon ridges are coned to `s`.
//! 4. *Refine the upper bound* ([`Tolerance::refine_at_cap`]) when a cap (iterations,
//!    facets: [`Tolerance::max_facets`], at most [`MAX_FACETS`]) stopped the run
//!    before the gap was met: a local descent of `h_P(u)/h_L(u)` over directions from
//!    the best queried direction and the lowest-key facets' normals. It only lowers the
//!    upper bound, and every direction it evaluates is a supporting halfspace.
//!
//! ## Facet bookkeeping (what makes a step cheap in ℝ^{6k})
//! A facet coned from a horizon ridge gets its normal in O(d): the ridge's orthogonal
//! complement is spanned by the normals of the removed facet and its outside neighbour,
//! so the new normal is their combination orthogonal to `s − r` (`r` a ridge vertex). It
//! is kept only when its offsets over the facet's vertices agree to [`NORMAL_EPS`]·s,
//! else the normal is recomputed by orthogonalization. New facets are connected to each
//! other by rotating about each (d−3)-face through the removed facets (local, O(d) a
//! step) instead of hashing all ridges; hashing remains the fallback.
//!
//! ## Why the bounds are certified
//! *Upper*: for any direction `a`, `P ⊆ {x : a·x ≤ h_P(a)}`, so `λ·L ⊆ P` needs
//! `λ·h_L(a) ≤ h_P(a)`. *Lower*: the facets of `Q` form a closed surface around the origin
//! made of simplices whose vertices are points of `P`; every ray from the origin leaves it
//! through one simplex `F`, whose cone `conv(0, F)` lies in `P`. For `x ∈ L` on a ray that
//! leaves through `F` at `y = t·x`, `a_F·y ≥ b_F` where `b_F` is the **smallest** `a_F·v`
//! over `F`'s vertices; so `λ·x ∈ [0, y] ⊆ P` whenever `λ·h_L(a_F) ≤ b_F`. Using the
//! smallest vertex offset makes the bound independent of how accurately the normal was
//! computed; only the surface's topology matters, which beneath–beyond keeps.
//! Closed here means: every ridge of a facet is shared, as a vertex set, with exactly one
//! other facet (a cycle mod 2). The surface may meet itself along a (d−3)-face — the
//! tolerance of the visibility test can pinch a visible region — without harm: each step
//! replaces facets the new point lies strictly beyond by the cone from it, which leaves
//! the origin's winding number mod 2 at one, so every ray still crosses the surface. What
//! must hold is that every pairing joins equal ridges; the connection walk and the
//! re-pointing of outside neighbours check it (a pinched surface is where the first
//! matching slot can be the wrong one: the cause of issue 18's two-box panic).
//!
//! ## Tolerance policy
//! All tolerances are relative to the scale `s = Σ_j max_{w ∈ G_j} |w|` (an upper bound on
//! `|h_P(u)|` for unit `u`): [`FACET_EPS`] (on a facet / sees a facet), [`AFFINE_EPS`]
//! (independence in the initial simplex), [`INTERIOR_MARGIN`] (the origin is interior); all
//! in [`crate::wrench::tolerance`], which says why they differ from the closure LP's.
//! Coplanar support points (the force rays of one friction cone) are handled by the
//! facet test: a point within `FACET_EPS·s` of a facet's hyperplane is on it and is not
//! inserted, so coplanar points give several simplicial facets on one hyperplane, each of
//! which may be confirmed.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::DVector;

use super::{Bounds, EngineFacet, EngineResult, ForceModel, MeasureError, Target, Tolerance};
use crate::wrench::WrenchSystem;

pub use crate::wrench::tolerance::{AFFINE_EPS, FACET_EPS, INTERIOR_MARGIN, NORMAL_EPS};
/// Cap on the number of facets the engine may create (memory guard for ℝ^{6k}); when
/// reached the bounds found so far are returned with `exact = false`.
pub const MAX_FACETS: usize = 400_000;
/// Longest rotation about a (d−3)-face when connecting new facets (a guard; the cycle of
/// facets about a face is short, and a ridge left open is matched by hashing).
const WALK_CAP: usize = 1 << 16;

/// Groups of points standing for `P = ⊕_j conv({0} ∪ G_j)` (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SupportSet {
    dim: usize,
    /// Points, row-major: point `i` is `data[i*dim..(i+1)*dim]`.
    data: Vec<f64>,
    /// Group `j` is the point range `groups[j]`.
    groups: Vec<(usize, usize)>,
    /// Original index of each stored point.
    original: Vec<usize>,
    /// `Σ_j max |w|`.
    scale: f64,
}

impl SupportSet {
    /// One group: `P = conv({0} ∪ points)`. Indices reported are into `points`.
    pub fn hull(points: &[DVector<f64>]) -> Self {
        let dim = points.first().map_or(0, |p| p.len());
        Self::build(dim, vec![points.iter().enumerate().collect()])
    }

    /// Groups of points given by the caller: `P = ⊕_j conv({0} ∪ groups[j])`. Indices
    /// reported are positions in the concatenation of the groups.
    pub fn minkowski(groups: &[Vec<DVector<f64>>]) -> Self {
        let dim = groups.iter().flatten().next().map_or(0, |p| p.len());
        let mut k = 0;
        let gs = groups
            .iter()
            .map(|g| {
                g.iter()
                    .map(|p| {
                        k += 1;
                        (k - 1, p)
                    })
                    .collect()
            })
            .collect();
        Self::build(dim, gs)
    }

    /// The feasible wrench set of a system under a force model. Indices reported are into
    /// the system's wrenches in contact order.
    pub fn from_system(sys: &WrenchSystem, model: &ForceModel) -> Result<Self, MeasureError> {
        let mut starts = Vec::with_capacity(sys.contacts.len());
        let mut k = 0;
        for c in &sys.contacts {
            starts.push(k);
            k += c.len();
        }
        let contact = |i: usize| -> Vec<(usize, &DVector<f64>)> {
            sys.contacts[i]
                .iter()
                .enumerate()
                .map(|(j, w)| (starts[i] + j, w))
                .collect()
        };
        let groups: Vec<Vec<(usize, &DVector<f64>)>> = match model {
            ForceModel::Sum => vec![(0..sys.contacts.len()).flat_map(contact).collect()],
            ForceModel::Max => (0..sys.contacts.len()).map(contact).collect(),
            ForceModel::Groups(gs) => {
                let mut seen = vec![0usize; sys.contacts.len()];
                for g in gs {
                    for &i in g {
                        if i >= seen.len() {
                            return Err(MeasureError::BadGroups(format!(
                                "contact index {i} out of range (there are {} contacts)",
                                seen.len()
                            )));
                        }
                        seen[i] += 1;
                    }
                }
                if let Some(i) = seen.iter().position(|&s| s != 1) {
                    return Err(MeasureError::BadGroups(format!(
                        "contact {i} appears in {} groups",
                        seen[i]
                    )));
                }
                gs.iter()
                    .map(|g| g.iter().flat_map(|&i| contact(i)).collect())
                    .collect()
            }
        };
        Ok(Self::build(sys.dim, groups))
    }

    fn build(dim: usize, groups: Vec<Vec<(usize, &DVector<f64>)>>) -> Self {
        let mut data = Vec::new();
        let mut original = Vec::new();
        let mut ranges = Vec::new();
        let mut scale = 0.0;
        for g in groups {
            let start = original.len();
            let mut m: f64 = 0.0;
            for (i, p) in g {
                data.extend(p.iter().map(|&x| if x.is_finite() { x } else { 0.0 }));
                original.push(i);
                m = m.max(p.norm());
            }
            if original.len() > start {
                ranges.push((start, original.len()));
            }
            scale += if m.is_finite() { m } else { 0.0 };
        }
        SupportSet {
            dim,
            data,
            groups: ranges,
            original,
            scale,
        }
    }

    /// Dimension `d`.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of stored points.
    pub fn len(&self) -> usize {
        self.original.len()
    }

    /// True when there are no points (then `P = {0}`).
    pub fn is_empty(&self) -> bool {
        self.original.is_empty()
    }

    /// Number of groups (Minkowski summands).
    pub fn group_count(&self) -> usize {
        self.groups.len()
    }

    /// Scale `Σ_j max_{w ∈ G_j} |w|` of the tolerances.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Point `i` (storage order).
    pub fn point(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// The points of each group (storage order), as vectors.
    pub fn group_points(&self) -> Vec<Vec<DVector<f64>>> {
        self.groups
            .iter()
            .map(|&(a, b)| {
                (a..b)
                    .map(|i| DVector::from_column_slice(self.point(i)))
                    .collect()
            })
            .collect()
    }

    /// The same set with every point mapped by `f` (e.g. a change of torque reference).
    pub fn map_points(&self, f: impl Fn(&[f64]) -> Vec<f64>) -> Self {
        let mut data = Vec::with_capacity(self.data.len());
        let mut scale = 0.0;
        for &(a, b) in &self.groups {
            let mut m: f64 = 0.0;
            for i in a..b {
                let q = f(self.point(i));
                m = m.max(q.iter().map(|x| x * x).sum::<f64>().sqrt());
                data.extend(q);
            }
            scale += m;
        }
        SupportSet {
            dim: self.dim,
            data,
            groups: self.groups.clone(),
            original: self.original.clone(),
            scale,
        }
    }

    /// `h_P(u)`; writes the arg max into `out` and the chosen storage indices into
    /// `chosen`.
    pub fn support_into(&self, u: &[f64], out: &mut [f64], chosen: &mut Vec<u32>) -> f64 {
        let d = self.dim;
        out.iter_mut().for_each(|x| *x = 0.0);
        chosen.clear();
        let mut h = 0.0;
        for &(a, b) in &self.groups {
            let mut best = 0.0;
            let mut arg = usize::MAX;
            for i in a..b {
                let p = &self.data[i * d..(i + 1) * d];
                let v = dot(p, u);
                if v > best {
                    best = v;
                    arg = i;
                }
            }
            if arg != usize::MAX {
                h += best;
                chosen.push(arg as u32);
                for (o, x) in out.iter_mut().zip(&self.data[arg * d..(arg + 1) * d]) {
                    *o += x;
                }
            }
        }
        h
    }

    /// `h_P(u)` alone.
    pub fn support_value(&self, u: &[f64]) -> f64 {
        let d = self.dim;
        let mut h = 0.0;
        for &(a, b) in &self.groups {
            let mut best: f64 = 0.0;
            for i in a..b {
                best = best.max(dot(&self.data[i * d..(i + 1) * d], u));
            }
            h += best;
        }
        h
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The support function of a target, precomputed.
enum TargetFn {
    Ball,
    Blocks(usize),
    Vertices { dim: usize, data: Vec<f64> },
    Sum(Vec<(usize, Vec<f64>)>),
}

impl TargetFn {
    fn new(t: &Target, dim: usize) -> Self {
        let flat = |vs: &[DVector<f64>]| -> Vec<f64> {
            vs.iter()
                .filter(|v| v.len() == dim)
                .flat_map(|v| v.iter().copied())
                .collect()
        };
        match t {
            Target::Ball => TargetFn::Ball,
            Target::BallPerBody { block } => TargetFn::Blocks((*block).max(1)),
            Target::Polytope(vs) => TargetFn::Vertices {
                dim,
                data: flat(vs),
            },
            Target::PolytopeSum(ls) => TargetFn::Sum(ls.iter().map(|vs| (dim, flat(vs))).collect()),
        }
    }

    /// `h_L(u)` for a unit `u`.
    fn h(&self, u: &[f64]) -> f64 {
        match self {
            TargetFn::Ball => dot(u, u).sqrt(),
            TargetFn::Blocks(b) => u.chunks(*b).map(|c| dot(c, c).sqrt()).sum(),
            TargetFn::Vertices { dim, data } => max_dot(data, *dim, u),
            TargetFn::Sum(ls) => ls
                .iter()
                .map(|(d, data)| max_dot(data, *d, u).max(0.0))
                .sum(),
        }
    }
}

impl TargetFn {
    /// Adds a subgradient of `h_L` at `u` to `out` (`∂h_L(u)` holds the maximizing
    /// points of `L`).
    fn add_subgradient(&self, u: &[f64], out: &mut [f64]) {
        let arg_add = |data: &[f64], dim: usize, out: &mut [f64], positive_only: bool| {
            let mut best = if positive_only {
                0.0
            } else {
                f64::NEG_INFINITY
            };
            let mut arg = None;
            for v in data.chunks(dim.max(1)) {
                let x = dot(v, u);
                if x > best {
                    best = x;
                    arg = Some(v);
                }
            }
            if let Some(v) = arg {
                out.iter_mut().zip(v).for_each(|(o, x)| *o += x);
            }
        };
        match self {
            TargetFn::Ball => {
                let n = dot(u, u).sqrt();
                if n > 0.0 {
                    out.iter_mut().zip(u).for_each(|(o, x)| *o += x / n);
                }
            }
            TargetFn::Blocks(b) => {
                for (oc, uc) in out.chunks_mut(*b).zip(u.chunks(*b)) {
                    let n = dot(uc, uc).sqrt();
                    if n > 0.0 {
                        oc.iter_mut().zip(uc).for_each(|(o, x)| *o += x / n);
                    }
                }
            }
            TargetFn::Vertices { dim, data } => arg_add(data, *dim, out, false),
            TargetFn::Sum(ls) => {
                for (d, data) in ls {
                    arg_add(data, *d, out, true);
                }
            }
        }
    }
}

/// Starting directions of [`Engine::refine_upper`] (the best queried direction and the
/// normals of the lowest-key facets).
const REFINE_STARTS: usize = 12;
/// Descent steps per start in [`Engine::refine_upper`].
const REFINE_STEPS: usize = 150;
/// Backtracking halvings of one line search in [`Engine::refine_upper`].
const REFINE_LINE_STEPS: usize = 6;
/// Initial and smallest sampling angle (radians) of [`Engine::refine_upper`].
const REFINE_DELTA: f64 = 1e-2;
const REFINE_MIN_DELTA: f64 = 1e-7;
/// Seed of the sampled directions (results are reproducible).
const REFINE_SEED: u64 = 0x5EED_0001;

/// The least-norm point of the convex hull of the rows of `g` (`d` per row) into `out`,
/// by Frank–Wolfe with exact line search.
fn min_norm_point(g: &[f64], d: usize, out: &mut [f64]) {
    out.copy_from_slice(&g[..d]);
    for _ in 0..200 {
        let xx = dot(out, out);
        let Some((k, xk)) = g
            .chunks_exact(d)
            .map(|r| dot(out, r))
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return;
        };
        let gap = xx - xk;
        if gap <= 1e-12 * xx {
            return;
        }
        let r = &g[k * d..(k + 1) * d];
        let dd: f64 = out.iter().zip(r).map(|(x, y)| (x - y) * (x - y)).sum();
        if dd <= 0.0 {
            return;
        }
        let gamma = (gap / dd).clamp(0.0, 1.0);
        out.iter_mut()
            .zip(r)
            .for_each(|(x, y)| *x += gamma * (y - *x));
    }
}

fn max_dot(data: &[f64], dim: usize, u: &[f64]) -> f64 {
    if dim == 0 {
        return f64::NEG_INFINITY;
    }
    data.chunks(dim)
        .map(|v| dot(v, u))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// `b / h_L(a)`, +∞ when `h_L(a) ≤ 0` (the facet constrains no scaling of `L`).
fn ratio(b: f64, hl: f64) -> f64 {
    if hl > 0.0 {
        b / hl
    } else {
        f64::INFINITY
    }
}

/// Per-facet scalars. The facet's vertices, neighbours and normal live in flat arrays of
/// the engine (`d` entries per facet): vertex `k` is opposite the ridge shared with
/// neighbour `k`.
#[derive(Debug, Clone, Copy)]
struct Facet {
    /// Smallest `a·v` over the vertices.
    b_min: f64,
    /// Largest `a·v` over the vertices.
    b_max: f64,
    key: f64,
    alive: bool,
}

#[derive(PartialEq)]
struct HeapItem(f64, u32);
impl Eq for HeapItem {}
impl PartialOrd for HeapItem {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for HeapItem {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on the key, ties by facet index (deterministic).
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Scratch buffers of [`Engine::push_facet`] (reused, so a facet costs no allocation).
#[derive(Default)]
struct FacetWork {
    /// Orthonormal basis of the facet's span, flat (`d` per row).
    basis: Vec<f64>,
    tmp: Vec<f64>,
    normal: Vec<f64>,
    aux: Vec<f64>,
    /// Input: the new facet's vertices and neighbours, and a guess of its normal.
    verts: Vec<u32>,
    nbr: Vec<u32>,
    guess: Vec<f64>,
    /// Input for a facet coned from a horizon ridge: `(visible facet, outside
    /// neighbour, position of the new vertex in verts)`. Both facets contain the ridge,
    /// so the new normal lies in the span of their normals (the fast path).
    parents: Option<(u32, u32, usize)>,
}

/// Scratch lists of [`Engine::insert`].
#[derive(Default)]
struct InsertWork {
    point: Vec<f64>,
    stack: Vec<u32>,
    visible: Vec<u32>,
    horizon: Vec<(u32, usize)>,
    new: Vec<u32>,
    /// Open-addressing table of ridges through the new vertex: `(hash of the ridge's
    /// vertex set, facet, position of the vertex left out)`.
    table: Vec<(u64, u32, u32)>,
    /// Ridges `(new facet, position)` the walk did not match.
    left: Vec<(u32, u32)>,
}

struct Engine<'a> {
    set: &'a SupportSet,
    target: TargetFn,
    d: usize,
    scale: f64,
    /// Vertex coordinates, row-major.
    vx: Vec<f64>,
    /// Storage indices chosen for each vertex: vertex `i`'s are
    /// `labels[loff[i]..loff[i + 1]]`.
    labels: Vec<u32>,
    loff: Vec<usize>,
    facets: Vec<Facet>,
    /// Facet vertices, `d` per facet.
    fverts: Vec<u32>,
    /// Facet neighbours, `d` per facet (neighbour `k` across the ridge opposite vertex `k`).
    fnbr: Vec<u32>,
    /// Facet outward unit normals, `d` per facet.
    fnormal: Vec<f64>,
    center: Vec<f64>,
    mark: Vec<u32>,
    stamp: u32,
    /// Per-vertex stamps of [`Engine::same_ridge`].
    vmark: Vec<u32>,
    vstamp: u32,
    /// Phase: keys are computed only in the expansion phase.
    keyed: bool,
    heap: BinaryHeap<HeapItem>,
    queries: usize,
    scratch: Vec<f64>,
    chosen: Vec<u32>,
    /// A copy of the direction being queried.
    dir: Vec<f64>,
    fw: FacetWork,
    iw: InsertWork,
}

enum Init {
    Ok,
    Flat(Vec<f64>),
}

/// Runs the engine on `P = set` and target `L`. With `threshold = Some(ρ₀)` the run stops
/// as soon as the lower bound reaches `ρ₀` (`reached_threshold = true`).
pub fn run(
    set: &SupportSet,
    target: &Target,
    tol: &Tolerance,
    threshold: Option<f64>,
) -> EngineResult {
    run_collect(set, target, tol, threshold, None).0
}

/// As [`run`], also returning the outward unit normals of the final polytope's facets
/// whose key is at most `factor · lower`, nearest first, at most `max` of them
/// (`collect = Some((factor, max))`). Each normal `a` gives a valid halfspace
/// `{x : a·x ≤ h_P(a)}` of `P` (used as cuts by the ellipsoid measure).
pub fn run_collect(
    set: &SupportSet,
    target: &Target,
    tol: &Tolerance,
    threshold: Option<f64>,
    collect: Option<(f64, usize)>,
) -> (EngineResult, Vec<DVector<f64>>) {
    let d = set.dim();
    let not_closure = |sep: Option<Vec<f64>>, iterations: usize| EngineResult {
        bounds: Bounds::new(0.0, 0.0, iterations, "expanding-polytope"),
        closure: false,
        facet: None,
        confirmed: false,
        separating: sep.map(DVector::from_vec),
        reached_threshold: false,
        below_threshold: false,
        best_query: None,
        support: Vec::new(),
    };
    if d == 0 || set.is_empty() || set.scale().is_nan() || set.scale() <= 0.0 {
        let sep = if d > 0 {
            let mut e = vec![0.0; d];
            e[0] = 1.0;
            Some(e)
        } else {
            None
        };
        return (not_closure(sep, 0), Vec::new());
    }
    let mut e = Engine {
        set,
        target: TargetFn::new(target, d),
        d,
        scale: set.scale(),
        vx: Vec::new(),
        labels: Vec::new(),
        loff: vec![0],
        facets: Vec::new(),
        fverts: Vec::new(),
        fnbr: Vec::new(),
        fnormal: Vec::new(),
        center: vec![0.0; d],
        mark: Vec::new(),
        stamp: 0,
        vmark: Vec::new(),
        vstamp: 0,
        keyed: false,
        heap: BinaryHeap::new(),
        queries: 0,
        scratch: vec![0.0; d],
        chosen: Vec::new(),
        dir: Vec::with_capacity(d),
        fw: FacetWork::default(),
        iw: InsertWork::default(),
    };
    match e.initial_simplex() {
        Init::Ok => {}
        Init::Flat(sep) => return (not_closure(Some(sep), e.queries), Vec::new()),
    }
    if let Some(sep) = e.enclose_origin(tol.max_iterations) {
        return (not_closure(sep, e.queries), Vec::new());
    }
    e.expand(tol, threshold, collect)
}

/// An order-independent hash term of a vertex index (splitmix64 finalizer): the hash of a
/// vertex set is the wrapping sum of its members' terms.
#[inline]
fn mix(v: u32) -> u64 {
    let mut z = u64::from(v).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Projects `g` onto the complement of the flat orthonormal `basis` (into `tmp`) and keeps
/// it in `normal` when its relative residual beats `best`.
fn try_dir(
    g: &[f64],
    basis: &[f64],
    d: usize,
    tmp: &mut Vec<f64>,
    normal: &mut Vec<f64>,
    best: &mut f64,
) {
    tmp.clear();
    tmp.extend_from_slice(g);
    orthogonalize(tmp, basis, d);
    let n = dot(tmp, tmp).sqrt() / dot(g, g).sqrt().max(f64::MIN_POSITIVE);
    if n > *best {
        *best = n;
        std::mem::swap(normal, tmp);
    }
}

impl<'a> Engine<'a> {
    fn vertex(&self, i: u32) -> &[f64] {
        let i = i as usize;
        &self.vx[i * self.d..(i + 1) * self.d]
    }

    fn vertex_count(&self) -> usize {
        self.loff.len() - 1
    }

    fn normal(&self, f: u32) -> &[f64] {
        let f = f as usize;
        &self.fnormal[f * self.d..(f + 1) * self.d]
    }

    fn verts(&self, f: u32) -> &[u32] {
        let f = f as usize;
        &self.fverts[f * self.d..(f + 1) * self.d]
    }

    /// Queries `h_P(u)`, storing the point as a new (tentative) vertex; returns
    /// `(value, vertex index)`.
    fn query(&mut self, u: &[f64]) -> (f64, u32) {
        self.queries += 1;
        let h = self
            .set
            .support_into(u, &mut self.scratch, &mut self.chosen);
        let idx = self.vertex_count() as u32;
        self.vx.extend_from_slice(&self.scratch);
        self.labels.extend_from_slice(&self.chosen);
        self.loff.push(self.labels.len());
        (h, idx)
    }

    /// Queries along the normal of facet `f`.
    fn query_normal(&mut self, f: u32) -> (f64, u32) {
        let mut dir = std::mem::take(&mut self.dir);
        dir.clear();
        dir.extend_from_slice(self.normal(f));
        let r = self.query(&dir);
        self.dir = dir;
        r
    }

    /// Forgets the last queried vertex (it was not inserted).
    /// The input points used by the vertices of the live facets (`closed`: the surface
    /// that proves the lower bound), or by every vertex found (a step left the surface
    /// open); sorted, without duplicates.
    fn certificate_points(&self, closed: bool) -> Vec<usize> {
        let mut used = vec![!closed; self.vertex_count()];
        if closed {
            for (i, f) in self.facets.iter().enumerate() {
                if f.alive {
                    for &v in &self.fverts[i * self.d..(i + 1) * self.d] {
                        used[v as usize] = true;
                    }
                }
            }
        }
        let mut out: Vec<usize> = (0..used.len())
            .filter(|&v| used[v])
            .flat_map(|v| {
                self.labels[self.loff[v]..self.loff[v + 1]]
                    .iter()
                    .map(|&i| self.set.original[i as usize])
            })
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    fn drop_last(&mut self) {
        self.loff.pop();
        let n = self.vertex_count();
        self.labels.truncate(self.loff[n]);
        self.vx.truncate(n * self.d);
    }

    fn initial_simplex(&mut self) -> Init {
        let d = self.d;
        let aff = AFFINE_EPS * self.scale;
        // Orthonormal basis of the differences to the first point, flat.
        let mut basis: Vec<f64> = Vec::with_capacity(d * d);
        let mut chosen: Vec<u32> = Vec::new();
        // First point: the support point along the first coordinate axis that gives a
        // non-zero point (any point will do).
        let mut first = None;
        for j in 0..d {
            for sgn in [1.0, -1.0] {
                let mut u = vec![0.0; d];
                u[j] = sgn;
                let (h, i) = self.query(&u);
                if h > 0.0 {
                    first = Some(i);
                    break;
                }
                self.drop_last();
            }
            if first.is_some() {
                break;
            }
        }
        let Some(v0) = first else {
            // Every point is the origin.
            let mut e = vec![0.0; d];
            e[0] = 1.0;
            return Init::Flat(e);
        };
        chosen.push(v0);
        while chosen.len() < d + 1 {
            let u = complement_direction(&basis, d);
            let base = self.vertex(v0).to_vec();
            let (_, i1) = self.query(&u);
            let off1 = dot(&u, self.vertex(i1)) - dot(&u, &base);
            let minus: Vec<f64> = u.iter().map(|x| -x).collect();
            let (_, i2) = self.query(&minus);
            let off2 = dot(&u, self.vertex(i2)) - dot(&u, &base);
            let (off, i) = if off1.abs() >= off2.abs() {
                self.drop_last();
                (off1, i1)
            } else {
                // Keep the second: it moves into the first one's slot.
                self.remove_vertex(i1);
                (off2, i1)
            };
            if off.abs() <= aff {
                // P lies in the hyperplane {u·x = u·v0}, which contains the origin.
                let s = if dot(&u, &base) > 0.0 { -1.0 } else { 1.0 };
                return Init::Flat(u.iter().map(|x| x * s).collect());
            }
            let mut r: Vec<f64> = self
                .vertex(i)
                .iter()
                .zip(&base)
                .map(|(a, b)| a - b)
                .collect();
            orthogonalize(&mut r, &basis, d);
            let n = dot(&r, &r).sqrt();
            basis.extend(r.iter().map(|x| x / n));
            chosen.push(i);
        }
        // Centre: centroid of the simplex (stays strictly inside Q forever).
        let mut c = vec![0.0; d];
        for &i in &chosen {
            for (cj, x) in c.iter_mut().zip(self.vertex(i)) {
                *cj += x / (d + 1) as f64;
            }
        }
        self.center = c;
        // Facet k is opposite chosen[k]; its neighbour across the ridge opposite vertex
        // chosen[j] is facet j.
        for k in 0..=d {
            self.fw.verts.clear();
            self.fw
                .verts
                .extend((0..=d).filter(|&j| j != k).map(|j| chosen[j]));
            self.fw.nbr.clear();
            self.fw
                .nbr
                .extend((0..=d).filter(|&j| j != k).map(|j| j as u32));
            self.push_facet(false);
        }
        Init::Ok
    }

    /// Removes vertex `i`, which must be the last-but-one; the last moves into its slot.
    fn remove_vertex(&mut self, i: u32) {
        let d = self.d;
        let last = self.vertex_count() - 1;
        let i = i as usize;
        debug_assert_eq!(i + 1, last);
        self.vx.copy_within(last * d..(last + 1) * d, i * d);
        let (a, b) = (self.loff[i], self.loff[last]);
        let len_last = self.labels.len() - b;
        self.labels.copy_within(b.., a);
        self.labels.truncate(a + len_last);
        self.loff[last] = a + len_last;
        self.drop_last();
    }

    /// Appends the facet spanned by `fw.verts` with neighbours `fw.nbr` (normal from the
    /// guess `fw.guess` when `use_guess`, else from the centre or the axes), oriented away
    /// from the centre. Returns its index.
    fn push_facet(&mut self, use_guess: bool) -> u32 {
        let d = self.d;
        let Engine {
            vx,
            fw,
            center,
            fverts,
            fnbr,
            fnormal,
            facets,
            mark,
            target,
            keyed,
            scale,
            ..
        } = self;
        let FacetWork {
            basis,
            tmp,
            normal,
            aux,
            verts,
            nbr,
            guess,
            parents,
        } = fw;
        let vert = |i: u32| &vx[i as usize * d..(i as usize + 1) * d];
        let v0 = vert(verts[0]);
        // Smallest and largest `a·v` over the vertices, with `a` oriented away from the
        // centre.
        let orient_and_offsets = |normal: &mut Vec<f64>| -> (f64, f64) {
            if dot(normal, v0) - dot(normal, center) < 0.0 {
                normal.iter_mut().for_each(|x| *x = -*x);
            }
            let mut b_min = f64::INFINITY;
            let mut b_max = f64::NEG_INFINITY;
            for &v in verts.iter() {
                let o = dot(normal, vert(v));
                b_min = b_min.min(o);
                b_max = b_max.max(o);
            }
            (b_min, b_max)
        };
        // Fast path, O(d) plus the O(d²) check: the ridge's orthogonal complement is
        // spanned by the normals `a_f`, `a_n` of the two facets through it, and the new
        // normal is the combination orthogonal to `s − r` (`r` a ridge vertex). It is
        // kept only when its offsets over all vertices agree to `NORMAL_EPS · scale`
        // (the accuracy of a fresh orthogonalization), else the normal is recomputed.
        let mut fast: Option<(f64, f64)> = None;
        if let Some((f, n, apex)) = parents.take() {
            let af = &fnormal[f as usize * d..(f as usize + 1) * d];
            let an = &fnormal[n as usize * d..(n as usize + 1) * d];
            let sv = vert(verts[apex]);
            let r = vert(verts[if apex == 0 { 1 } else { 0 }]);
            let c1 = dot(an, sv) - dot(an, r);
            let c2 = dot(af, sv) - dot(af, r);
            normal.clear();
            normal.extend(af.iter().zip(an).map(|(x, y)| c1 * x - c2 * y));
            let len = dot(normal, normal).sqrt();
            if len > 0.0 && len.is_finite() {
                normal.iter_mut().for_each(|x| *x /= len);
                let (b_min, b_max) = orient_and_offsets(normal);
                if b_max - b_min <= NORMAL_EPS * *scale {
                    fast = Some((b_min, b_max));
                }
            }
        }
        let (b_min, b_max) = match fast {
            Some(offsets) => offsets,
            None => {
                Self::normal_by_orthogonalization(
                    d, use_guess, v0, center, verts, vx, basis, tmp, normal, aux, guess,
                );
                orient_and_offsets(normal)
            }
        };
        let key = if *keyed {
            ratio(b_min, target.h(normal))
        } else {
            0.0
        };
        let id = facets.len() as u32;
        fverts.extend_from_slice(verts);
        fnbr.extend_from_slice(nbr);
        fnormal.extend_from_slice(normal);
        facets.push(Facet {
            b_min,
            b_max,
            key,
            alive: true,
        });
        mark.push(0);
        id
    }

    /// The unit normal of the facet spanned by `verts` into `normal`, by orthogonalizing
    /// against the span of the vertex differences: the guess (when `use_guess`), else the
    /// direction from the centre, else the coordinate axes (not yet oriented).
    #[allow(clippy::too_many_arguments)]
    fn normal_by_orthogonalization(
        d: usize,
        use_guess: bool,
        v0: &[f64],
        center: &[f64],
        verts: &[u32],
        vx: &[f64],
        basis: &mut Vec<f64>,
        tmp: &mut Vec<f64>,
        normal: &mut Vec<f64>,
        aux: &mut Vec<f64>,
        guess: &[f64],
    ) {
        let vert = |i: u32| &vx[i as usize * d..(i as usize + 1) * d];
        // Orthonormal basis of the differences to the first vertex.
        basis.clear();
        for &v in &verts[1..] {
            tmp.clear();
            tmp.extend(vert(v).iter().zip(v0).map(|(a, b)| a - b));
            orthogonalize(tmp, basis, d);
            let n = dot(tmp, tmp).sqrt();
            if n > 0.0 {
                basis.extend(tmp.iter().map(|x| x / n));
            }
        }
        // Normal: a guess with the span projected out; fall back to coordinate axes.
        normal.clear();
        let mut best = -1.0;
        if use_guess {
            try_dir(guess, basis, d, tmp, normal, &mut best);
        }
        if best < 0.5 {
            aux.clear();
            aux.extend(v0.iter().zip(center.iter()).map(|(a, b)| a - b));
            try_dir(aux, basis, d, tmp, normal, &mut best);
        }
        if best < 0.5 {
            for j in 0..d {
                aux.clear();
                aux.resize(d, 0.0);
                aux[j] = 1.0;
                try_dir(aux, basis, d, tmp, normal, &mut best);
                if best >= 0.5 {
                    break;
                }
            }
        }
        let n = dot(normal, normal).sqrt();
        if n > 0.0 {
            normal.iter_mut().for_each(|x| *x /= n);
        }
    }

    /// True when the ridge of facet `g` opposite position `j` equals the ridge of `h`
    /// opposite `k` as a vertex set. O(d) with vertex stamps.
    fn same_ridge(&mut self, g: u32, j: u32, h: u32, k: u32) -> bool {
        let d = self.d;
        self.vstamp = self.vstamp.wrapping_add(1);
        if self.vstamp == 0 {
            self.vmark.iter_mut().for_each(|m| *m = 0);
            self.vstamp = 1;
        }
        let st = self.vstamp;
        let (go, ho) = (g as usize * d, h as usize * d);
        for m in 0..d {
            if m != k as usize {
                self.vmark[self.fverts[ho + m] as usize] = st;
            }
        }
        (0..d).all(|m| m == j as usize || self.vmark[self.fverts[go + m] as usize] == st)
    }

    /// Beneath–beyond insertion of vertex `s` seen from facet `start`. Returns `false`
    /// when the new facets could not all be connected (a ridge through `s` with no
    /// partner). With every pairing between equal ridges each (d−3)-face of the horizon
    /// lies in an even number of its ridges and the hash fallback connects them all, so
    /// this is a guard, not an expected path: the surface would no longer be closed and
    /// the caller must stop; the bounds it held *before* this step stay certified.
    fn insert(&mut self, s: u32, start: u32) -> bool {
        let d = self.d;
        let eps = FACET_EPS * self.scale;
        self.stamp = self.stamp.wrapping_add(2);
        if self.stamp < 2 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 2;
        }
        let vis = self.stamp; // visible
        let non = self.stamp + 1; // checked, not visible
        let mut w = std::mem::take(&mut self.iw);
        w.point.clear();
        w.point.extend_from_slice(self.vertex(s));
        w.stack.clear();
        w.stack.push(start);
        self.mark[start as usize] = vis;
        w.visible.clear();
        w.visible.push(start);
        w.horizon.clear();
        while let Some(f) = w.stack.pop() {
            for i in 0..d {
                let n = self.fnbr[f as usize * d + i];
                let m = self.mark[n as usize];
                if m == vis {
                    continue;
                }
                if m != non {
                    if dot(self.normal(n), &w.point) - self.facets[n as usize].b_max > eps {
                        self.mark[n as usize] = vis;
                        w.visible.push(n);
                        w.stack.push(n);
                        continue;
                    }
                    self.mark[n as usize] = non;
                }
                w.horizon.push((f, i));
            }
        }
        for &f in &w.visible {
            self.facets[f as usize].alive = false;
        }
        if self.vmark.len() < self.vertex_count() {
            self.vmark.resize(self.vertex_count(), 0);
        }
        w.new.clear();
        for &(f, i) in &w.horizon {
            let fo = f as usize * d;
            let n = self.fnbr[fo + i];
            self.fw.verts.clear();
            self.fw.verts.extend_from_slice(&self.fverts[fo..fo + d]);
            self.fw.verts[i] = s;
            self.fw.nbr.clear();
            self.fw.nbr.resize(d, u32::MAX);
            self.fw.nbr[i] = n;
            self.fw.guess.clear();
            self.fw.guess.extend_from_slice(&self.fnormal[fo..fo + d]);
            self.fw.parents = Some((f, n, i));
            let id = self.push_facet(true);
            // Re-point the outside neighbour, and the removed facet's slot to the new
            // facet (read by the walk below; removed facets are never traversed again).
            // The slot of `n` across the same ridge: `n` may meet `f` across two ridges
            // where the surface is pinched, so the first slot naming `f` can be the wrong
            // one (the same ridge, as a vertex set, is what keeps every ridge paired).
            let no = n as usize * d;
            if let Some(j) = (0..d)
                .find(|&j| self.fnbr[no + j] == f && self.same_ridge(id, i as u32, n, j as u32))
            {
                self.fnbr[no + j] = id;
            }
            self.fnbr[fo + i] = id;
            w.new.push(id);
        }
        // Connect the new facets to each other across ridges through `s`. The new facet
        // `g` of horizon ridge `(f, i)` meets its neighbour across the ridge opposite
        // position `j` in the (d−3)-face `R = verts(f) ∖ {v_i, v_j}`: rotate about `R`
        // through removed facets, starting across `f`'s ridge opposite `j`, until a
        // slot points to a new facet (a horizon ridge). O(d) per step and local; any
        // ridge the walk cannot close (inconsistent visibility) is matched by hashing.
        let first_new = w.new.first().copied().unwrap_or(u32::MAX);

        w.left.clear();
        for a in 0..w.new.len() {
            let g = w.new[a];
            let (f, i) = w.horizon[a];
            for j in 0..d {
                if j == i || self.fnbr[g as usize * d + j] != u32::MAX {
                    continue;
                }
                let (mut cur, mut keep, mut drop) = (f as usize, i, j);
                let mut found = None;
                for _ in 0..WALK_CAP {
                    let nxt = self.fnbr[cur * d + drop];
                    if nxt == u32::MAX {
                        break;
                    }
                    if nxt >= first_new {
                        found = Some((nxt, keep));
                        break;
                    }
                    let nx = nxt as usize;
                    if self.mark[nx] != vis {
                        break;
                    }
                    let kv = self.fverts[cur * d + keep];
                    let q = self.fnbr[nx * d..(nx + 1) * d]
                        .iter()
                        .position(|&x| x as usize == cur);
                    let p = self.fverts[nx * d..(nx + 1) * d]
                        .iter()
                        .position(|&x| x == kv);
                    let (Some(q), Some(p)) = (q, p) else {
                        break;
                    };
                    (cur, keep, drop) = (nx, q, p);
                }
                // A match joins only the same ridge, as a vertex set.
                let matched = found.filter(|&(h, k)| {
                    h != g && self.fnbr[h as usize * d + k] == u32::MAX && {
                        let same = self.same_ridge(g, j as u32, h, k as u32);
                        #[cfg(test)]
                        if !same {
                            probe::MISMATCH.with(|c| c.set(c.get() + 1));
                        }
                        same || walk_unchecked()
                    }
                });
                match matched {
                    Some((h, k)) => {
                        self.fnbr[g as usize * d + j] = h;
                        self.fnbr[h as usize * d + k] = g;
                    }
                    None => w.left.push((g, j as u32)),
                }
            }
        }
        // Fallback: an open-addressing table keyed by the hash of each left ridge's
        // vertex set; equal hashes are confirmed by comparing the vertex sets.
        let count = w.left.len();
        let size = (2 * count).next_power_of_two().max(4);
        let mask = size - 1;
        const EMPTY: u32 = u32::MAX;
        const USED: u32 = u32::MAX - 1;
        w.table.clear();
        w.table.resize(size, (0, EMPTY, 0));
        let hs = mix(s);
        for a in 0..w.left.len() {
            let (g, j) = w.left[a];
            let j = j as usize;
            if self.fnbr[g as usize * d + j] != u32::MAX {
                continue;
            }
            let vs = self.verts(g);
            let total = vs.iter().fold(0u64, |acc, &v| acc.wrapping_add(mix(v)));
            let h = total.wrapping_sub(mix(vs[j])).wrapping_sub(hs);
            let mut slot = (h as usize) & mask;
            loop {
                let (th, tg, tk) = w.table[slot];
                if tg == EMPTY {
                    w.table[slot] = (h, g, j as u32);
                    break;
                }
                if th == h && tg != USED && self.same_ridge(g, j as u32, tg, tk) {
                    self.fnbr[g as usize * d + j] = tg;
                    self.fnbr[tg as usize * d + tk as usize] = g;
                    w.table[slot].1 = USED;
                    break;
                }
                slot = (slot + 1) & mask;
            }
        }
        #[cfg(test)]
        probe::after_insert(self, &w);
        let closed = w.new.iter().all(|&g| {
            let go = g as usize * d;
            self.fnbr[go..go + d].iter().all(|&n| n != u32::MAX)
        });
        #[cfg(test)]
        if !closed {
            probe::OPEN.with(|c| c.set(c.get() + 1));
        }
        if closed {
            for &g in &w.new {
                let f = &self.facets[g as usize];
                // Expansion: keyed by b/h_L(a); enclosing the origin: by the offset b.
                let k = if self.keyed { f.key } else { f.b_min };
                self.heap.push(HeapItem(k, g));
            }
        }
        self.iw = w;
        closed
    }

    /// Phase 2: grow Q until the origin is strictly inside. Returns `Some(separating)`
    /// when it is not in the interior of P.
    fn enclose_origin(&mut self, max_iter: usize) -> Option<Option<Vec<f64>>> {
        let ceps = INTERIOR_MARGIN * self.scale;
        self.heap.clear();
        for (i, f) in self.facets.iter().enumerate() {
            if f.alive {
                self.heap.push(HeapItem(f.b_min, i as u32));
            }
        }
        loop {
            let HeapItem(b, f) = self.heap.pop()?;
            if !self.facets[f as usize].alive {
                continue;
            }
            if b > ceps {
                // The smallest offset is positive: the origin is strictly inside Q.
                return None;
            }
            let (h, s) = self.query_normal(f);
            let a = || self.normal(f).to_vec();
            if h <= 2.0 * ceps {
                return Some(Some(a()));
            }
            if self.queries > max_iter || self.facets.len() > MAX_FACETS {
                // Give up proving closure: report no closure along the best direction.
                return Some(Some(a()));
            }
            if dot(self.normal(f), self.vertex(s)) - self.facets[f as usize].b_max
                <= FACET_EPS * self.scale
            {
                // Numerically stuck on a facet through (almost) the origin.
                return Some(Some(a()));
            }
            if !self.insert(s, f) {
                // The surface could not be closed around the new point: give up proving
                // closure, as at the caps.
                return Some(Some(self.normal(f).to_vec()));
            }
        }
    }

    /// `(φ(u), tangent gradient of φ at unit u)` with `φ = h_P/h_L` (a gradient of the
    /// piece active at `u`); `φ = +∞` when `h_L(u) ≤ 0`.
    fn phi_grad(&mut self, u: &[f64], point: &mut [f64], grad: &mut [f64]) -> f64 {
        self.queries += 1;
        let mut chosen = std::mem::take(&mut self.chosen);
        let h = self.set.support_into(u, point, &mut chosen);
        self.chosen = chosen;
        let hl = self.target.h(u);
        let phi = ratio(h, hl);
        grad.iter_mut().for_each(|g| *g = 0.0);
        if phi.is_finite() {
            self.target.add_subgradient(u, grad);
            grad.iter_mut()
                .zip(point.iter())
                .for_each(|(g, p)| *g = (p - phi * *g) / hl);
            let c = dot(grad, u);
            grad.iter_mut().zip(u).for_each(|(g, x)| *g -= c * x);
        }
        phi
    }

    /// Tightens the upper bound when the expansion stopped on a cap: a descent of
    /// `φ(u) = h_P(u)/h_L(u)` over unit directions from `starts` by gradient sampling
    /// (the step follows the least-norm convex combination of the gradients at `u` and
    /// at `d + 1` seeded random directions within an angle `δ`, which crosses the kinks
    /// of the piecewise-smooth `φ`; a step is kept only when it lowers `φ`, and `δ`
    /// shrinks when none does). Every direction evaluated is a supporting halfspace of
    /// `P`, so the result stays a certified upper bound. Returns the smallest `φ` seen
    /// (at most `upper`).
    fn refine_upper(&mut self, starts: &[Vec<f64>], mut upper: f64) -> f64 {
        use rand::{Rng, SeedableRng};
        let d = self.d;
        let m = d + 2;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(REFINE_SEED);
        let mut point = vec![0.0; d];
        let mut grads = vec![0.0; m * d];
        let mut trial = vec![0.0; d];
        let mut tg = vec![0.0; d];
        let mut q = vec![0.0; d];
        for u0 in starts {
            let n0 = dot(u0, u0).sqrt();
            if !(n0 > 0.0 && n0.is_finite()) {
                continue;
            }
            let mut u: Vec<f64> = u0.iter().map(|x| x / n0).collect();
            let mut phi = self.phi_grad(&u, &mut point, &mut grads[..d]);
            if !phi.is_finite() {
                continue;
            }
            upper = upper.min(phi);
            let mut delta = REFINE_DELTA;
            for _ in 0..REFINE_STEPS {
                // Gradients at u (row 0, fresh) and at sampled nearby directions,
                // projected on the tangent space at u.
                let _ = self.phi_grad(&u, &mut point, &mut grads[..d]);
                for k in 1..m {
                    trial
                        .iter_mut()
                        .for_each(|t| *t = rng.random_range(-1.0..1.0));
                    let c = dot(&trial, &u);
                    trial.iter_mut().zip(&u).for_each(|(t, x)| *t -= c * x);
                    let tn = dot(&trial, &trial).sqrt().max(f64::MIN_POSITIVE);
                    trial
                        .iter_mut()
                        .zip(&u)
                        .for_each(|(t, x)| *t = x + delta * *t / tn);
                    let tn = dot(&trial, &trial).sqrt();
                    trial.iter_mut().for_each(|t| *t /= tn);
                    let row = &mut grads[k * d..(k + 1) * d];
                    let _ = self.phi_grad(&trial, &mut tg, row);
                    let c = dot(row, &u);
                    row.iter_mut().zip(&u).for_each(|(g, x)| *g -= c * x);
                }
                min_norm_point(&grads, d, &mut q);
                let qn = dot(&q, &q).sqrt();
                let mut improved = false;
                if qn > 0.0 && qn.is_finite() {
                    let mut t = 4.0 * delta;
                    for _ in 0..REFINE_LINE_STEPS {
                        trial
                            .iter_mut()
                            .zip(u.iter().zip(&q))
                            .for_each(|(o, (x, g))| *o = x - t * g / qn);
                        let tn = dot(&trial, &trial).sqrt();
                        trial.iter_mut().for_each(|o| *o /= tn);
                        let p = self.phi_grad(&trial, &mut tg, &mut grads[d..2 * d]);
                        if p < phi {
                            phi = p;
                            std::mem::swap(&mut u, &mut trial);
                            improved = true;
                            break;
                        }
                        t *= 0.5;
                    }
                }
                upper = upper.min(phi);
                if !improved {
                    delta *= 0.1;
                    if delta < REFINE_MIN_DELTA {
                        break;
                    }
                }
            }
        }
        upper
    }

    /// [`Engine::refine_upper`] from the best queried direction `best_dir`, the normal of
    /// the facet `f` the run stopped on and the lowest-key facets in the heap.
    fn refine_at_stop(&mut self, best_dir: &[f64], f: u32, upper: f64) -> f64 {
        let mut starts = vec![best_dir.to_vec()];
        starts.push(self.normal(f).to_vec());
        let mut popped = Vec::new();
        while starts.len() < REFINE_STARTS {
            let Some(item) = self.heap.pop() else { break };
            if self.facets[item.1 as usize].alive {
                starts.push(self.normal(item.1).to_vec());
            }
            popped.push(item);
        }
        self.heap.extend(popped);
        self.refine_upper(&starts, upper)
    }

    fn expand(
        mut self,
        tol: &Tolerance,
        threshold: Option<f64>,
        collect: Option<(f64, usize)>,
    ) -> (EngineResult, Vec<DVector<f64>>) {
        let d = self.d;
        self.keyed = true;
        self.heap.clear();
        for i in 0..self.facets.len() {
            if self.facets[i].alive {
                let k = ratio(
                    self.facets[i].b_min,
                    self.target.h(&self.fnormal[i * d..(i + 1) * d]),
                );
                self.facets[i].key = k;
                self.heap.push(HeapItem(k, i as u32));
            }
        }
        let eps = FACET_EPS * self.scale;
        let mut upper = f64::INFINITY;
        let mut best_dir: Vec<f64> = Vec::new();
        let mut reached = false;
        let mut below = false;
        let mut confirmed = false;
        // False when a step left the surface open: the live facets are then not the
        // certificate, and every vertex found stands in for it.
        let mut closed = true;
        let mut last: Option<(u32, f64)> = None;
        while let Some(HeapItem(key, f)) = self.heap.pop() {
            if !self.facets[f as usize].alive {
                continue;
            }
            let lower = key;
            if threshold.is_some_and(|t| lower >= t) {
                reached = true;
                self.heap.push(HeapItem(key, f));
                last = Some((f, f64::NAN));
                break;
            }
            let hl = self.target.h(self.normal(f));
            let (h, s) = self.query_normal(f);
            if ratio(h, hl) < upper {
                upper = ratio(h, hl);
                best_dir.clear();
                best_dir.extend_from_slice(self.normal(f));
            }
            let excess = h - self.facets[f as usize].b_max;
            if excess <= eps {
                confirmed = true;
                self.drop_last();
                self.heap.push(HeapItem(key, f));
                last = Some((f, h));
                break;
            }
            if threshold.is_some_and(|t| upper < t) {
                // Proven below ρ₀ by the supporting halfspace along `best_dir`.
                below = true;
                self.drop_last();
                self.heap.push(HeapItem(key, f));
                last = Some((f, f64::NAN));
                break;
            }
            let gap_ok = upper - lower <= tol.rel_gap * upper;
            let facet_cap = tol.max_facets.min(MAX_FACETS);
            if gap_ok || self.queries >= tol.max_iterations || self.facets.len() >= facet_cap {
                self.drop_last();
                if !gap_ok && tol.refine_at_cap {
                    // Stopped on a cap: tighten the upper bound.
                    upper = self.refine_at_stop(&best_dir, f, upper);
                }
                self.heap.push(HeapItem(key, f));
                last = Some((f, f64::NAN));
                break;
            }
            if !self.insert(s, f) {
                // The step left the surface open: stop with the bounds certified before
                // it (`lower` is the key of `f`, a facet of the closed surface that was;
                // its data stays stored though the step removed it).
                if tol.refine_at_cap {
                    upper = self.refine_at_stop(&best_dir, f, upper);
                }
                closed = false;
                last = Some((f, f64::NAN));
                break;
            }
        }
        let Some((f, h)) = last else {
            // No facet left (cannot happen with a closed surface): report nothing certain.
            let r = EngineResult {
                bounds: Bounds::new(0.0, upper, self.queries, "expanding-polytope"),
                closure: true,
                facet: None,
                confirmed: false,
                separating: None,
                reached_threshold: false,
                below_threshold: false,
                best_query: None,
                support: Vec::new(),
            };
            return (r, Vec::new());
        };
        #[cfg(test)]
        probe::at_end(&self);
        let lower = self.facets[f as usize].key;
        let mut support: Vec<usize> = self
            .verts(f)
            .iter()
            .flat_map(|&v| {
                self.labels[self.loff[v as usize]..self.loff[v as usize + 1]]
                    .iter()
                    .map(|&i| self.set.original[i as usize])
            })
            .collect();
        support.sort_unstable();
        support.dedup();
        let facet = EngineFacet {
            normal: DVector::from_column_slice(self.normal(f)),
            offset: if confirmed {
                h
            } else {
                self.facets[f as usize].b_min
            },
            support_points: support,
            vertices: self
                .verts(f)
                .iter()
                .map(|&v| DVector::from_column_slice(self.vertex(v)))
                .collect(),
        };
        let mut near = Vec::new();
        if let Some((factor, max)) = collect {
            let mut fs: Vec<(f64, usize)> = self
                .facets
                .iter()
                .enumerate()
                .filter(|(_, g)| g.alive && g.key.is_finite() && g.key <= factor * lower)
                .map(|(i, g)| (g.key, i))
                .collect();
            fs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            near = fs
                .into_iter()
                .take(max)
                .map(|(_, i)| DVector::from_column_slice(self.normal(i as u32)))
                .collect();
        }
        let r = EngineResult {
            bounds: Bounds::new(lower, upper, self.queries, "expanding-polytope"),
            closure: true,
            facet: Some(facet),
            confirmed,
            separating: None,
            reached_threshold: reached,
            below_threshold: below && !reached,
            best_query: (!best_dir.is_empty()).then(|| DVector::from_vec(best_dir)),
            support: self.certificate_points(closed),
        };
        (r, near)
    }
}

/// Removes from `r` its components along the rows of the flat orthonormal `basis` (`d`
/// per row), twice, for accuracy.
fn orthogonalize(r: &mut [f64], basis: &[f64], d: usize) {
    for _ in 0..2 {
        for b in basis.chunks_exact(d) {
            let c = dot(r, b);
            r.iter_mut().zip(b).for_each(|(x, y)| *x -= c * y);
        }
    }
}

/// A unit vector orthogonal to the flat orthonormal `basis` (the coordinate axis with the
/// largest residual, orthogonalized).
fn complement_direction(basis: &[f64], d: usize) -> Vec<f64> {
    let mut best = Vec::new();
    let mut bn = -1.0;
    for j in 0..d {
        let mut r = vec![0.0; d];
        r[j] = 1.0;
        orthogonalize(&mut r, basis, d);
        let n = dot(&r, &r).sqrt();
        if n > bn + 1e-12 {
            bn = n;
            best = r;
        }
    }
    best.iter().map(|x| x / bn).collect()
}

#[cfg(test)]
fn walk_unchecked() -> bool {
    probe::unchecked()
}
#[cfg(not(test))]
fn walk_unchecked() -> bool {
    false
}

/// Test-only probes of [`Engine::insert`]: how often the tolerance pinched a visible set,
/// and the first combinatorial defect of the surface.
#[cfg(test)]
mod probe {
    use super::{Engine, InsertWork};
    use std::cell::{Cell, RefCell};
    use std::collections::HashMap;

    thread_local! {
        /// Insertions whose horizon held some (d−3)-face more than twice (counted while
        /// `CHECK` is on).
        pub static PINCHED: Cell<usize> = const { Cell::new(0) };
        /// Insertions seen.
        pub static INSERTS: Cell<usize> = const { Cell::new(0) };
        /// Count pinches at every insertion and check the whole surface at the end of
        /// every run.
        pub static CHECK: Cell<bool> = const { Cell::new(false) };
        /// Walk matches whose ridges differ as vertex sets.
        pub static MISMATCH: Cell<usize> = const { Cell::new(0) };
        /// Insertions that left a ridge unconnected.
        pub static OPEN: Cell<usize> = const { Cell::new(0) };
        /// Accept the walk's match unchecked (the engine before the fix).
        pub static UNCHECKED: Cell<bool> = const { Cell::new(false) };
        /// The first defect found.
        pub static DEFECT: RefCell<Option<String>> = const { RefCell::new(None) };
    }

    fn sorted_without(vs: &[u32], skip: &[usize]) -> Vec<u32> {
        let mut r: Vec<u32> = vs
            .iter()
            .enumerate()
            .filter(|(k, _)| !skip.contains(k))
            .map(|(_, &v)| v)
            .collect();
        r.sort_unstable();
        r
    }

    pub(super) fn unchecked() -> bool {
        UNCHECKED.with(|c| c.get())
    }

    pub(super) fn after_insert(e: &Engine, w: &InsertWork) {
        INSERTS.with(|c| c.set(c.get() + 1));
        if !CHECK.with(|c| c.get()) {
            return;
        }
        let d = e.d;
        let mut faces: HashMap<Vec<u32>, usize> = HashMap::new();
        for &(f, i) in &w.horizon {
            for k in 0..d {
                if k != i {
                    *faces
                        .entry(sorted_without(e.verts(f), &[i, k]))
                        .or_default() += 1;
                }
            }
        }
        if faces.values().any(|&c| c > 2) {
            PINCHED.with(|c| c.set(c.get() + 1));
        }
    }

    /// At the end of a run (with `CHECK` on): the final surface, whose smallest key is
    /// the lower bound, is checked whole.
    pub(super) fn at_end(e: &Engine) {
        if CHECK.with(|c| c.get()) && DEFECT.with(|x| x.borrow().is_none()) {
            if let Some(msg) = surface_defect(e) {
                DEFECT.with(|x| *x.borrow_mut() = Some(msg));
            }
        }
    }

    /// The first violation of what the lower bound needs of the surface: every slot of a
    /// live facet names a live facet that holds the same ridge (as a vertex set) and
    /// points back. (Around a (d−3)-face the facets may form several cycles — a pinch —
    /// without harm: see the module's "Why the bounds are certified".)
    pub(super) fn surface_defect(e: &Engine) -> Option<String> {
        let d = e.d;
        for (g, f) in e.facets.iter().enumerate() {
            if !f.alive {
                continue;
            }
            let g = g as u32;
            let vs = e.verts(g);
            for j in 0..d {
                let h = e.fnbr[g as usize * d + j];
                if h == u32::MAX {
                    return Some(format!("facet {g}: slot {j} unset"));
                }
                if !e.facets[h as usize].alive {
                    return Some(format!("facet {g}: slot {j} names removed facet {h}"));
                }
                let ridge = sorted_without(vs, &[j]);
                let hv = e.verts(h);
                let Some(k) = (0..d).find(|&k| sorted_without(hv, &[k]) == ridge) else {
                    return Some(format!(
                        "facet {g}: neighbour {h} lacks the ridge of slot {j}"
                    ));
                };
                if e.fnbr[h as usize * d + k] != g {
                    return Some(format!("facet {g}: neighbour {h} does not point back"));
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(xs: &[f64]) -> DVector<f64> {
        DVector::from_column_slice(xs)
    }

    #[test]
    fn the_engines_flat_target_agrees_with_the_target_support_and_argmax() {
        use crate::measure::ball::{target_argmax, target_support};
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x7A6E);
        let d = 6;
        let vs = crate::measure::testing::random_points(&mut rng, 7, d);
        let mut sum = vec![vs[..3].to_vec(), vs[3..].to_vec()];
        for (j, l) in sum.iter_mut().enumerate() {
            for v in l.iter_mut() {
                v.rows_mut(3 * (1 - j), 3).fill(0.0);
            }
        }
        let targets = [
            Target::Ball,
            Target::BallPerBody { block: 3 },
            Target::Polytope(vs.clone()),
            Target::PolytopeSum(sum),
        ];
        for t in &targets {
            let f = TargetFn::new(t, d);
            for u in crate::measure::testing::random_points(&mut rng, 40, d) {
                let u = u.normalize();
                let h = target_support(t, &u);
                assert!(
                    (f.h(u.as_slice()) - h.max(0.0)).abs() < 1e-12 || h < 0.0,
                    "{t:?}"
                );
                let mut g = vec![0.0; d];
                f.add_subgradient(u.as_slice(), &mut g);
                let z = target_argmax(t, &u);
                if !matches!(t, Target::Polytope(_)) || h > 0.0 {
                    let diff = (DVector::from_vec(g) - z).norm();
                    assert!(diff < 1e-12, "{t:?}: {diff}");
                }
            }
        }
    }

    #[test]
    fn cube_vertices_give_distance_to_faces() {
        let mut pts = Vec::new();
        for i in 0..8 {
            pts.push(v(&[
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -2.0 } else { 2.0 },
                if i & 4 == 0 { -3.0 } else { 3.0 },
            ]));
        }
        let r = run(
            &SupportSet::hull(&pts),
            &Target::Ball,
            &Tolerance::default(),
            None,
        );
        assert!(r.closure && r.confirmed);
        assert!((r.bounds.value - 1.0).abs() < 1e-12, "{:?}", r.bounds);
        assert!(r.bounds.exact);
    }

    #[test]
    fn origin_outside_gives_separating_direction() {
        let pts = vec![v(&[1.0, 0.0]), v(&[1.0, 1.0]), v(&[2.0, -1.0])];
        let r = run(
            &SupportSet::hull(&pts),
            &Target::Ball,
            &Tolerance::default(),
            None,
        );
        assert!(!r.closure);
        let a = r.separating.unwrap();
        for p in &pts {
            assert!(a.dot(p) <= 1e-9);
        }
    }

    #[test]
    fn flat_set_is_not_closure() {
        let pts = vec![
            v(&[1.0, 0.0, 0.0]),
            v(&[-1.0, 0.0, 0.0]),
            v(&[0.0, 1.0, 0.0]),
            v(&[0.0, -1.0, 0.0]),
        ];
        let r = run(
            &SupportSet::hull(&pts),
            &Target::Ball,
            &Tolerance::default(),
            None,
        );
        assert!(!r.closure);
        assert!(r.separating.unwrap()[2].abs() > 0.99);
    }

    #[test]
    fn minkowski_of_segments_is_a_box() {
        // ⊕ [0, e_i] ⊕ [0, −e_i] = the cube [−1, 1]^3.
        let mut groups = Vec::new();
        for i in 0..3 {
            for s in [1.0, -1.0] {
                let mut e = vec![0.0; 3];
                e[i] = s;
                groups.push(vec![v(&e)]);
            }
        }
        let r = run(
            &SupportSet::minkowski(&groups),
            &Target::Ball,
            &Tolerance::default(),
            None,
        );
        assert!((r.bounds.value - 1.0).abs() < 1e-12);
        let r = run(
            &SupportSet::minkowski(&groups),
            &Target::Polytope(vec![v(&[1.0, 1.0, 1.0]), v(&[-1.0, -1.0, -1.0])]),
            &Tolerance::default(),
            None,
        );
        assert!((r.bounds.value - 1.0).abs() < 1e-12);
    }

    /// Random points around the origin in ℝ^d (a set in closure for n ≫ d).
    fn cloud(n: usize, d: usize, seed: u64) -> Vec<DVector<f64>> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let p = DVector::from_fn(d, |_, _| rng.random_range(-1.0..1.0));
                p.normalize() * rng.random_range(0.3..1.0)
            })
            .collect()
    }

    #[test]
    fn a_threshold_above_the_value_stops_on_a_supporting_halfspace_below_it() {
        let targets = [
            Target::Ball,
            Target::BallPerBody { block: 3 },
            Target::Polytope(cloud(8, 6, 99)),
        ];
        let mut stopped_early = 0;
        for (k, target) in targets.iter().enumerate() {
            for seed in 0..20 {
                let pts = cloud(60, 6, seed);
                let set = SupportSet::hull(&pts);
                let exact = run(&set, target, &Tolerance::default(), None);
                assert!(exact.closure && exact.bounds.exact);
                let rho = exact.bounds.value;
                let t = rho * 1.05;
                let r = run(&set, target, &Tolerance::default(), Some(t));
                assert!(!r.reached_threshold);
                // Certified on both sides, whichever way the run ended.
                assert!(r.bounds.lower <= rho * (1.0 + 1e-9), "{k}/{seed}");
                assert!(r.bounds.upper >= rho * (1.0 - 1e-9), "{k}/{seed}");
                assert!(r.bounds.upper < t, "{k}/{seed}: the run proves ρ < ρ₀");
                assert!(r.below_threshold || r.confirmed, "{k}/{seed}");
                if r.below_threshold {
                    stopped_early += 1;
                    assert!(r.bounds.iterations <= exact.bounds.iterations);
                    // The halfspace along the best query holds P and cuts t·L.
                    let a = r.best_query.as_ref().expect("a queried direction");
                    let h_p = pts.iter().map(|p| p.dot(a)).fold(0.0, f64::max);
                    let h_l = TargetFn::new(target, 6).h(a.as_slice());
                    assert!(h_p / h_l < t, "{k}/{seed}: {} vs {t}", h_p / h_l);
                    assert!((h_p / h_l - r.bounds.upper).abs() <= 1e-12 * t);
                }
                // A threshold below the value is reached with a lower bound at it.
                let r = run(&set, target, &Tolerance::default(), Some(rho * 0.95));
                assert!(r.reached_threshold && !r.below_threshold);
                assert!(r.bounds.lower >= rho * 0.95);
            }
        }
        // The others met a confirmed facet first (20 of the 60 stopped early here).
        assert!(
            stopped_early >= 10,
            "{stopped_early} of 60 runs stopped below ρ₀"
        );
    }

    #[test]
    fn the_certificate_points_alone_hold_the_lower_bound() {
        for seed in 0..30 {
            let d = [3, 6, 8][seed as usize % 3];
            let pts = cloud(80, d, 100 + seed);
            for rel_gap in [1e-12, 1e-2] {
                for threshold in [None, Some(0.1)] {
                    let r = run(
                        &SupportSet::hull(&pts),
                        &Target::Ball,
                        &Tolerance::with_rel_gap(rel_gap),
                        threshold,
                    );
                    assert!(r.closure);
                    assert!(!r.support.is_empty() && r.support.len() < pts.len());
                    assert!(r.support.windows(2).all(|w| w[0] < w[1]));
                    let sub: Vec<DVector<f64>> =
                        r.support.iter().map(|&i| pts[i].clone()).collect();
                    let again = run(
                        &SupportSet::hull(&sub),
                        &Target::Ball,
                        &Tolerance::default(),
                        None,
                    );
                    assert!(
                        again.bounds.value >= r.bounds.lower * (1.0 - 1e-9),
                        "seed {seed}: the {} points hold {} < {}",
                        sub.len(),
                        again.bounds.value,
                        r.bounds.lower
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod stack_tests {
    //! Issue 18: two boxes stacked (a two-link URDF assembly, ℝ¹²) once panicked the
    //! engine in `insert` on a neighbour slot left unconnected. These runs cover the wrench
    //! sets such a stack gives: table supports, part–part contacts at the interface
    //! corners, clamps on a grid of face points (many coplanar and symmetric wrenches).
    use super::*;
    use crate::measure::cross;
    use crate::wrench::{BodyFrame, ConeApprox, Contact, ContactModel, FrictionOptions, Space};
    use nalgebra::{Point3, Vector3};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The wrenches of two unit cubes stacked on the table, with 1–4 clamps on grid
    /// points of their free faces.
    fn stack(seed: u64) -> Vec<DVector<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let grid = [-0.5, -0.25, 0.0, 0.25, 0.5];
        let pick = |rng: &mut ChaCha8Rng| grid[rng.random_range(0..grid.len())];
        let model = ContactModel::Coulomb { mu: 0.25 };
        let mut cs = Vec::new();
        for (x, y) in [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)] {
            cs.push(Contact {
                point: Point3::new(x, y, 0.0),
                normal: Vector3::z(),
                body: 0,
                reaction_body: None,
                model,
            });
            cs.push(Contact {
                point: Point3::new(x, y, 1.0),
                normal: Vector3::z(),
                body: 1,
                reaction_body: Some(0),
                model,
            });
        }
        for _ in 0..rng.random_range(1..5) {
            let body = rng.random_range(0..2usize);
            let zc = 0.5 + body as f64;
            let (a, b, c) = (pick(&mut rng), pick(&mut rng), pick(&mut rng));
            let (p, n) = match rng.random_range(0..5) {
                0 => (Point3::new(a, b, zc + 0.5), -Vector3::z()),
                1 => (Point3::new(0.5, a, zc + c), -Vector3::x()),
                2 => (Point3::new(-0.5, a, zc + c), Vector3::x()),
                3 => (Point3::new(a, 0.5, zc + c), -Vector3::y()),
                _ => (Point3::new(a, -0.5, zc + c), Vector3::y()),
            };
            cs.push(Contact {
                point: p,
                normal: n,
                body,
                reaction_body: None,
                model,
            });
        }
        let frames: Vec<BodyFrame> = (0..2)
            .map(|b| BodyFrame {
                torque_reference: Point3::new(0.0, 0.0, 0.5 + b as f64),
                characteristic_length: 0.866,
            })
            .collect();
        let friction = FrictionOptions {
            cone_points: [3, 4, 8][seed as usize % 3],
            approx: if seed % 2 == 0 {
                ConeApprox::EdgesOnly
            } else {
                ConeApprox::UnitForces
            },
        };
        let sys = WrenchSystem::new(Space::Spatial, &cs, &frames, &friction).expect("system");
        sys.all_wrenches().cloned().collect()
    }

    #[test]
    fn a_run_stopped_by_its_facet_cap_brackets_the_exact_value() {
        let (mut capped, mut closed, mut lowered) = (0, 0, 0);
        for seed in 0..24 {
            let set = SupportSet::hull(&stack(seed));
            for target in [Target::BallPerBody { block: 6 }, Target::Ball] {
                let exact = run(&set, &target, &Tolerance::default(), None);
                if !exact.closure {
                    continue;
                }
                closed += 1;
                assert!(exact.bounds.exact, "{seed}: {:?}", exact.bounds);
                let v = exact.bounds.value;
                let tol = Tolerance {
                    max_facets: 100,
                    ..Tolerance::default()
                };
                let r = run(&set, &target, &tol, None);
                let b = &r.bounds;
                assert!(
                    b.lower <= v * (1.0 + 1e-9) && v <= b.upper * (1.0 + 1e-9),
                    "{seed}: {b:?} against {v}"
                );
                // Without the descent at the cap: the same expansion (same lower bound),
                // an upper bound that still brackets and that the descent only lowers.
                let plain = run(
                    &set,
                    &target,
                    &Tolerance {
                        refine_at_cap: false,
                        ..tol
                    },
                    None,
                );
                let p = &plain.bounds;
                assert_eq!(p.lower, b.lower, "{seed}");
                assert!(
                    v <= p.upper * (1.0 + 1e-9) && b.upper <= p.upper,
                    "{seed}: {p:?} against {v} and {b:?}"
                );
                if !b.exact {
                    capped += 1;
                    if b.upper < p.upper {
                        lowered += 1;
                    }
                }
            }
        }
        assert!(
            closed >= 8 && capped * 2 >= closed && lowered > 0,
            "runs in closure {closed}, stopped by the cap {capped}, upper bound lowered by the descent {lowered}"
        );
        eprintln!("capped {capped} of {closed}; the descent lowered {lowered} upper bounds");
    }

    #[test]
    fn two_box_stacks_give_bracketing_bounds() {
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        let mut closed = 0;
        for seed in 0..24 {
            let pts = stack(seed);
            for sub in 0..3 {
                let ps: Vec<DVector<f64>> = if sub == 0 {
                    pts.clone()
                } else {
                    pts.iter()
                        .filter(|_| rng.random_bool(0.7))
                        .cloned()
                        .collect()
                };
                let set = SupportSet::hull(&ps);
                for target in [Target::BallPerBody { block: 6 }, Target::Ball] {
                    let r = run(&set, &target, &Tolerance::default(), None);
                    let b = &r.bounds;
                    assert!(b.lower.is_finite() && b.upper.is_finite(), "{seed}/{sub}");
                    assert!(b.lower <= b.upper, "{seed}/{sub}: {b:?}");
                    if !r.closure {
                        continue;
                    }
                    closed += 1;
                    // The axis-ray LP bounds are certified independently: the two brackets
                    // must overlap.
                    let lp = cross::axis_ray_bounds(&set, &target)
                        .expect("LP")
                        .expect("ball target");
                    assert!(
                        lp.lower <= b.upper * (1.0 + 1e-7),
                        "{seed}/{sub}: {lp:?} {b:?}"
                    );
                    assert!(
                        b.lower <= lp.upper * (1.0 + 1e-7),
                        "{seed}/{sub}: {lp:?} {b:?}"
                    );
                }
            }
        }
        assert!(closed >= 20, "{closed}");
    }
}

#[cfg(test)]
mod pinch_tests {
    //! Issue 18's engine bug at its cause. Two boxes stacked once panicked `plan` with an
    //! index of u32::MAX in `insert`: a neighbour slot left unconnected by the insertion
    //! before. The chain: the visibility test, facet by facet with a tolerance, can give a
    //! *pinched* visible region (s beyond two facets around a (d−3)-face and within the
    //! tolerance of one between them), so the surface after the step meets itself along
    //! that face; a later step's local walk about such a face rotates into the other sheet
    //! and returned a facet whose ridge differs from the one being matched; pairing those
    //! broke the even count of every ridge the hash fallback relies on, and one ridge was
    //! left without a partner (the re-pointing of an outside neighbour, which took the
    //! first slot naming the removed facet, could do the same). The fix: a walk's match
    //! and a re-pointed slot are accepted only when the two ridges are the same vertex set
    //! (`same_ridge`, O(d)); every pairing is then between
    //! equal ridges, each (d−3)-face of a horizon lies in an even number of its ridges, and
    //! the hash fallback connects all new facets.
    use super::*;
    use crate::measure::cross;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `n` points of the lattice {−1, 0, 1}^d, each coordinate moved by up to `jitter`:
    /// near-degenerate sets whose facets nearly coincide.
    fn near_lattice(seed: u64, d: usize, n: usize, jitter: f64) -> Vec<DVector<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                DVector::from_iterator(
                    d,
                    (0..d).map(|_| {
                        rng.random_range(-1..=1) as f64 + rng.random_range(-1.0..1.0) * jitter
                    }),
                )
            })
            .collect()
    }

    fn counters() -> (usize, usize, usize) {
        (
            probe::PINCHED.with(|c| c.get()),
            probe::MISMATCH.with(|c| c.get()),
            probe::OPEN.with(|c| c.get()),
        )
    }

    /// Minkowski sums of near-lattice triples in ℝ⁸: 35 of seeds 0–399 left an insertion
    /// open in the engine before the fix (seeds 3, 17, 19 and 39 among the first 40).
    fn sum_set(seed: u64) -> SupportSet {
        let pts = near_lattice(seed, 8, 22, 1e-10);
        let groups: Vec<Vec<DVector<f64>>> = pts.chunks(3).map(|c| c.to_vec()).collect();
        SupportSet::minkowski(&groups)
    }

    #[test]
    fn the_walk_pairs_only_equal_ridges_so_pinched_surfaces_stay_closed() {
        const SEEDS: std::ops::Range<u64> = 0..40;
        // The engine before the fix: the walk's match taken unchecked.
        probe::UNCHECKED.with(|c| c.set(true));
        let (_, _, open0) = counters();
        for seed in SEEDS {
            run(&sum_set(seed), &Target::Ball, &Tolerance::default(), None);
        }
        let (_, wrong, open1) = counters();
        assert!(
            open1 - open0 >= 4,
            "the old engine's failure is no longer reproduced"
        );
        assert!(wrong > 0);
        // The engine: every insertion connected; at the end of every run, every slot a
        // live facet with the same ridge pointing back.
        probe::UNCHECKED.with(|c| c.set(false));
        probe::CHECK.with(|c| c.set(true));
        let (pinched0, _, _) = counters();
        let mut closed = 0;
        for seed in SEEDS {
            let set = sum_set(seed);
            let r = run(&set, &Target::Ball, &Tolerance::default(), None);
            if let Some(m) = probe::DEFECT.with(|x| x.borrow_mut().take()) {
                panic!("seed {seed}: {m}");
            }
            let b = &r.bounds;
            assert!(b.lower.is_finite() && b.upper.is_finite() && b.lower <= b.upper);
            if r.closure {
                closed += 1;
                // The axis-ray LP bracket is certified independently: the two overlap.
                let lp = cross::axis_ray_bounds(&set, &Target::Ball)
                    .expect("LP")
                    .expect("ball target");
                assert!(lp.lower <= b.upper * (1.0 + 1e-7), "{seed}: {lp:?} {b:?}");
                assert!(b.lower <= lp.upper * (1.0 + 1e-7), "{seed}: {lp:?} {b:?}");
            }
        }
        probe::CHECK.with(|c| c.set(false));
        let (pinched1, _, open2) = counters();
        assert_eq!(open2, open1, "an insertion left a ridge unconnected");
        assert!(
            pinched1 > pinched0,
            "no pinched visible region: the cause is not exercised"
        );
        assert!(closed >= 20, "{closed}");
        eprintln!(
            "old engine: {} open insertions, {wrong} walk matches of differing ridges; \
             engine: {} pinched insertions, none open, {closed} of {} with closure",
            open1 - open0,
            pinched1 - pinched0,
            SEEDS.end
        );
    }
}
