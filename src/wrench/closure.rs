//! Force closure and equilibrium tests by linear programming, with a margin and, when a
//! grasp or an assembly is not in closure, a diagnosis: a twist along which it can move and
//! the bodies that move.
//!
//! ## Definitions (§1.2.1, §1.5)
//! - *Equilibrium*: `0 ∈ conv{w_i}` — some non-trivial non-negative combination of the
//!   contact wrenches is zero.
//! - *Closure*: `0 ∈ int conv{w_i}`, equivalently the wrenches positively span ℝ^d
//!   (every external wrench can be resisted).
//!
//! ## Formulation
//! Let `P = conv({0} ∪ {w_i})` (the feasible wrench set of the `sum` force model: total
//! force at most 1). For each of the `2d` signed coordinate axes `σe_k` we solve the
//! ray-shooting LP
//!
//! ```text
//!   s_{k,σ} = max s   s.t.  Σ λ_i w_i = s σ e_k,  Σ λ_i ≤ 1,  λ ≥ 0,  s ≥ 0
//! ```
//!
//! (always feasible, bounded). The **margin** is `min_{k,σ} s_{k,σ}`: the largest `s` such
//! that the cross-polytope `s·conv{±e_k}` lies in `P` — the largest force or scaled torque
//! along every coordinate axis, in both senses, that the contacts can produce with total
//! force ≤ 1. The grasp is in closure exactly when the margin is positive (a cross-polytope
//! with `s > 0` has the origin in its interior, and `0 ∈ int P ⇔ 0 ∈ int conv{w_i}`).
//! The margin lies between the residual radius `r` of the ball measure and `√d·r`; it is
//! not invariant under rotations of the coordinate axes (use `clampwise measure` for the
//! ball). "Positive" means above `tolerance · max_i |w_i|` ([`LP_CLOSURE_MARGIN`]).
//!
//! Equilibrium is the LP `min Σ|r_j|` over `Σ λ_i w_i + r = 0`, `Σ λ_i = 1`, `λ ≥ 0`: the ℓ¹
//! distance from the origin to `conv{w_i}`, zero (up to the tolerance) in equilibrium.
//!
//! ## Twist (when not in closure)
//! By Farkas' lemma, `s_{k,σ} = 0` exactly when there is a `t` with `t·w_i ≥ 0` for all `i`
//! and `σ t_k < 0`. For each failing axis we solve `min σ t_k` s.t. `t·w_i ≥ 0`,
//! `|t|_∞ ≤ 1`, and combine the solutions with distinct positive weights (so that no
//! component cancels), normalized to `|t|_∞ = 1`. Such a `t` is a motion the contacts do
//! not prevent: every contact does non-negative work on it (the fingers can only push), so
//! contact is kept or broken, never penetrated, and the external wrench `−σe_k` does
//! positive work along it. The union of the supports of these twists is the set of all
//! coordinates any unprevented motion can have, so [`ClosureResult::moving_bodies`] lists
//! every body that can move.
//!
//! **Convention.** [`ClosureResult::twist`] is in *wrench coordinates* (the dual of the
//! wrench space): for body `j` the block is `[v, ℓ_j ω]` with `v` the velocity of the body's
//! torque reference point `m_j` and `ω` its angular velocity, because the power of the
//! wrench `[f, (p − m)×f/ℓ]` on that motion is `f·(v + ω×(p − m))`. [`to_body_twist`]
//! converts it to `[v, ω]` per body (planar: `[v_x, v_y, ω_z]`).
//!
//! ## Bisense wrenches
//! See [`super::bisense`]: the unisense wrenches are projected onto the orthogonal
//! complement of the span of the bisense ones and tested there
//! ([`closure_with_bisense`]).

use nalgebra::DVector;
use serde::Serialize;

use super::{BodyFrame, Space, WrenchSystem};
use crate::error::{Error, Result};

pub use super::tolerance::LP_CLOSURE_MARGIN;

/// A twist component below `TWIST_EPS` (the twist normalized to `|t|_∞ = 1`) counts as
/// zero when deciding which bodies move.
pub const TWIST_EPS: f64 = 1e-6;

/// Settings of the closure test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosureOptions {
    /// Relative tolerance (see [`LP_CLOSURE_MARGIN`]).
    pub tolerance: f64,
    /// Compute the twist and the moving bodies when not in closure (up to `2d` more LPs).
    pub diagnose: bool,
}

impl Default for ClosureOptions {
    fn default() -> Self {
        ClosureOptions {
            tolerance: LP_CLOSURE_MARGIN,
            diagnose: true,
        }
    }
}

/// How the closure answer was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClosureMethod {
    /// The ray-shooting LPs of the module docs.
    Lp,
    /// No wrenches (or all zero): nothing is held.
    NoWrenches,
    /// The bisense wrenches alone span the space: closure without any LP.
    BisenseSpan,
}

/// The answer of a closure test.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosureResult {
    /// `0 ∈ int conv{w_i}` (force closure).
    pub in_closure: bool,
    /// `0 ∈ conv{w_i}` (equilibrium).
    pub equilibrium: bool,
    /// The cross-polytope margin `min_{k,σ} s_{k,σ}` (0 when not in closure; see the
    /// module docs).
    pub margin: f64,
    /// `s_{k,σ}` for `+e_0, −e_0, +e_1, −e_1, …` (length `2d`). Empty when the system is
    /// not in equilibrium or not of full rank and diagnosis is off (the LPs are skipped).
    pub axis_margins: Vec<f64>,
    /// When not in closure (and diagnosis is on): a twist in wrench coordinates with
    /// `t·w_i ≥ 0` for all `i`, `|t|_∞ = 1` (see the module docs for the convention).
    pub twist: Option<DVector<f64>>,
    /// The bodies whose block of `twist` is non-zero (sorted).
    pub moving_bodies: Vec<usize>,
    /// Dimension of the space tested (`d`; for bisense, the dimension of `L^⊥`).
    pub dim: usize,
    /// How it was obtained.
    pub method: ClosureMethod,
}

/// Closure and equilibrium of a wrench system (blocks of size `sys.space.block_dim()`).
pub fn closure(sys: &WrenchSystem, opts: &ClosureOptions) -> Result<ClosureResult> {
    let ws: Vec<DVector<f64>> = sys.all_wrenches().cloned().collect();
    closure_of(&ws, sys.dim, sys.space.block_dim(), opts)
}

/// Closure and equilibrium of a plain list of wrenches in ℝ^`dim`; `block` is the size of
/// one body's block (for [`ClosureResult::moving_bodies`]; pass `dim` for one body).
pub fn closure_of(
    wrenches: &[DVector<f64>],
    dim: usize,
    block: usize,
    opts: &ClosureOptions,
) -> Result<ClosureResult> {
    check_wrenches(wrenches, dim)?;
    let block = block.max(1);
    let scale = wrenches.iter().map(|w| w.norm()).fold(0.0, f64::max);
    if wrenches.is_empty() || scale == 0.0 {
        // Nothing is held: every direction is free.
        let twist = (dim > 0).then(|| DVector::from_element(dim, 1.0));
        return Ok(ClosureResult {
            in_closure: dim == 0,
            equilibrium: !wrenches.is_empty(),
            margin: 0.0,
            axis_margins: vec![0.0; 2 * dim],
            moving_bodies: (0..dim.div_ceil(block)).collect(),
            twist: if opts.diagnose { twist } else { None },
            dim,
            method: ClosureMethod::NoWrenches,
        });
    }
    let tol = opts.tolerance * scale;
    let equilibrium = equilibrium_distance(wrenches, dim)? <= tol;
    // Cheap necessary conditions first: closure needs equilibrium and full rank. When one
    // fails and no diagnosis is wanted, the 2d ray-shooting LPs are skipped.
    let clearly_open = !equilibrium || !full_rank(wrenches, dim);
    let mut axis_margins = Vec::with_capacity(2 * dim);
    if !clearly_open || opts.diagnose {
        for k in 0..dim {
            for sigma in [1.0, -1.0] {
                axis_margins.push(ray_shoot_axis(wrenches, dim, k, sigma)?.max(0.0));
            }
        }
    }
    // Values within the tolerance of zero are zero (LP round-off).
    for s in axis_margins.iter_mut() {
        if *s <= tol {
            *s = 0.0;
        }
    }
    let margin = axis_margins.iter().copied().fold(f64::INFINITY, f64::min);
    let in_closure = !clearly_open && margin > tol;
    let mut twist = None;
    let mut moving_bodies = Vec::new();
    if !in_closure && opts.diagnose {
        let mut sum = DVector::zeros(dim);
        let mut count = 0usize;
        for (j, &s) in axis_margins.iter().enumerate() {
            if s > tol {
                continue;
            }
            let (k, sigma) = (j / 2, if j % 2 == 0 { 1.0 } else { -1.0 });
            if let Some(t) = free_twist(wrenches, dim, k, sigma, tol)? {
                // Distinct positive weights: no cancellation for generic inputs.
                let weight = 1.0 / (1.0 + 0.618_033_988_75 * count as f64);
                sum.axpy(weight, &t, 1.0);
                count += 1;
            }
        }
        let norm = sum.amax();
        if norm > 0.0 {
            sum /= norm;
            for x in sum.iter_mut() {
                if x.abs() < TWIST_EPS {
                    *x = 0.0;
                }
            }
            moving_bodies = (0..dim.div_ceil(block))
                .filter(|&b| (b * block..((b + 1) * block).min(dim)).any(|i| sum[i] != 0.0))
                .collect();
            twist = Some(sum);
        }
    }
    Ok(ClosureResult {
        in_closure,
        equilibrium,
        margin: if in_closure { margin } else { 0.0 },
        axis_margins,
        twist,
        moving_bodies,
        dim,
        method: ClosureMethod::Lp,
    })
}

/// Closure with bisense (bilateral) wrenches (§1.2.1): the unisense wrenches are
/// projected onto `L^⊥`, the orthogonal complement of `L = lin(bisense)`, and the interior
/// test is done there. The twist is lifted back to ℝ^`dim` (it is orthogonal to every
/// bisense wrench: bilateral constraints allow no motion along them).
pub fn closure_with_bisense(
    unisense: &[DVector<f64>],
    bisense: &[DVector<f64>],
    dim: usize,
    block: usize,
    opts: &ClosureOptions,
) -> Result<ClosureResult> {
    check_wrenches(unisense, dim)?;
    check_wrenches(bisense, dim)?;
    let proj = super::bisense::project(unisense, bisense, dim);
    let dp = proj.basis.ncols();
    if dp == 0 {
        return Ok(ClosureResult {
            in_closure: true,
            equilibrium: true,
            margin: 0.0,
            axis_margins: Vec::new(),
            twist: None,
            moving_bodies: Vec::new(),
            dim: 0,
            method: ClosureMethod::BisenseSpan,
        });
    }
    let mut r = closure_of(&proj.wrenches, dp, dp, opts)?;
    if !bisense.is_empty() {
        // With bisense wrenches equilibrium is also possible with only bisense forces.
        r.equilibrium = r.equilibrium || proj.rank > 0;
    }
    if let Some(t) = r.twist.take() {
        let mut full = &proj.basis * t;
        let norm = full.amax();
        if norm > 0.0 {
            full /= norm;
        }
        for x in full.iter_mut() {
            if x.abs() < TWIST_EPS {
                *x = 0.0;
            }
        }
        let block = block.max(1);
        r.moving_bodies = (0..dim.div_ceil(block))
            .filter(|&b| (b * block..((b + 1) * block).min(dim)).any(|i| full[i] != 0.0))
            .collect();
        r.twist = Some(full);
    } else {
        r.moving_bodies.clear();
    }
    Ok(r)
}

/// Converts a twist in wrench coordinates (`[v, ℓω]` per body) to body twists `[v, ω]` per
/// body (planar `[v_x, v_y, ω_z]`), using each body's characteristic length.
pub fn to_body_twist(space: Space, frames: &[BodyFrame], twist: &DVector<f64>) -> DVector<f64> {
    let b = space.block_dim();
    let mut out = twist.clone();
    for (j, f) in frames.iter().enumerate() {
        let lo = j * b + b / 2;
        for i in lo..((j + 1) * b).min(out.len()) {
            out[i] /= f.characteristic_length;
        }
    }
    out
}

/// True when the wrenches span ℝ^`dim` (singular values above `1e-9 · σ_max`).
fn full_rank(ws: &[DVector<f64>], dim: usize) -> bool {
    if ws.len() < dim {
        return false;
    }
    let m = nalgebra::DMatrix::from_columns(ws);
    let sv = m.singular_values();
    let smax = sv.amax();
    sv.len() == dim && sv.iter().all(|&x| x > 1e-9 * smax)
}

fn check_wrenches(ws: &[DVector<f64>], dim: usize) -> Result<()> {
    for (i, w) in ws.iter().enumerate() {
        if w.len() != dim {
            return Err(Error::Usage(format!(
                "wrench {i} has dimension {}, expected {dim}",
                w.len()
            )));
        }
        if !w.iter().all(|x| x.is_finite()) {
            return Err(Error::Usage(format!("wrench {i} is not finite")));
        }
    }
    Ok(())
}

/// ℓ¹ distance from the origin to `conv{w_i}` (LP).
pub fn equilibrium_distance(ws: &[DVector<f64>], dim: usize) -> Result<f64> {
    let n = ws.len();
    // Variables: λ (n), r⁺ (dim), r⁻ (dim).
    let mut p = lp::Lp::new(n + 2 * dim);
    for c in p.cost[n..].iter_mut() {
        *c = 1.0;
    }
    for j in 0..dim {
        let mut row: Vec<(usize, f64)> = ws.iter().enumerate().map(|(i, w)| (i, w[j])).collect();
        row.push((n + j, 1.0));
        row.push((n + dim + j, -1.0));
        p.add_eq(row, 0.0);
    }
    p.add_eq((0..n).map(|i| (i, 1.0)).collect(), 1.0);
    for i in 0..n + 2 * dim {
        p.nonneg(i);
    }
    let s = p.solve_optimal("equilibrium")?;
    Ok(s.objective.max(0.0))
}

/// `max s` with `s σ e_k ∈ conv({0} ∪ ws)`.
fn ray_shoot_axis(ws: &[DVector<f64>], dim: usize, k: usize, sigma: f64) -> Result<f64> {
    let mut dir = DVector::zeros(dim);
    dir[k] = sigma;
    ray_shoot(ws, &dir)
}

/// Ray shooting: the largest `s ≥ 0` with `s·dir ∈ conv({0} ∪ ws)` ([`ray_shot`] on one
/// group).
pub fn ray_shoot(ws: &[DVector<f64>], dir: &DVector<f64>) -> Result<f64> {
    ray_shot(&[ws], dir).map(|r| r.lambda)
}

/// The solution of one ray-shooting LP ([`ray_shot`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RayShot {
    /// `λ(q)` as the solver returned it (not certified: see `forces` and `dual`).
    pub lambda: f64,
    /// The forces `f_i ≥ 0`, one per point, the groups' points in order (solver values: a
    /// caller needing a point of `P` exactly clips and rescales).
    pub forces: Vec<f64>,
    /// The dual of the equality rows: up to sign the normal of the face of `P` the ray
    /// leaves through.
    pub dual: Vec<f64>,
}

/// The one ray-shooting LP: `max{λ : λ·q ∈ P}` for `P = ⊕_j conv({0} ∪ G_j)` (one group
/// is a plain hull with the origin), with its primal forces and dual. The LP in
/// `x = [λ, f_1..f_n]`: minimize `−λ` s.t. `λ q − Σ f_i w_i = 0`, `Σ_{i∈G_j} f_i ≤ 1` per
/// group, `f ≥ 0`, `λ ≥ 0` — always feasible (`λ = 0`); a solver that does not reach an
/// optimum is an [`Error::Numeric`] (never a silent value).
pub fn ray_shot(groups: &[&[DVector<f64>]], q: &DVector<f64>) -> Result<RayShot> {
    let d = q.len();
    let n: usize = groups.iter().map(|g| g.len()).sum();
    let mut p = lp::Lp::new(n + 1);
    p.cost[0] = -1.0;
    for r in 0..d {
        let mut row = Vec::new();
        if q[r] != 0.0 {
            row.push((0, q[r]));
        }
        for (col, w) in (1..).zip(groups.iter().flat_map(|g| g.iter())) {
            if w[r] != 0.0 {
                row.push((col, -w[r]));
            }
        }
        p.add_eq(row, 0.0);
    }
    let mut col = 1;
    for g in groups {
        p.add_le((col..col + g.len()).map(|j| (j, 1.0)).collect(), 1.0);
        col += g.len();
    }
    for j in 0..=n {
        p.nonneg(j);
    }
    let s = p.solve_optimal("ray-shooting LP")?;
    Ok(RayShot {
        lambda: s.x[0].max(0.0),
        forces: s.x[1..].to_vec(),
        dual: s.dual[..d].to_vec(),
    })
}

/// `min σ t_k` s.t. `t·w_i ≥ 0`, `|t|_∞ ≤ 1`; `Some(t)` when the minimum is below `−tol`.
fn free_twist(
    ws: &[DVector<f64>],
    dim: usize,
    k: usize,
    sigma: f64,
    tol: f64,
) -> Result<Option<DVector<f64>>> {
    let mut p = lp::Lp::new(dim);
    p.cost[k] = sigma;
    for w in ws {
        p.add_le(
            (0..dim)
                .filter(|&j| w[j] != 0.0)
                .map(|j| (j, -w[j]))
                .collect(),
            0.0,
        );
    }
    for j in 0..dim {
        p.add_le(vec![(j, 1.0)], 1.0);
        p.add_le(vec![(j, -1.0)], 1.0);
    }
    let s = p.solve_optimal("free twist")?;
    if s.objective < -tol.max(TWIST_EPS) {
        Ok(Some(DVector::from_vec(s.x)))
    } else {
        Ok(None)
    }
}

/// A small dense-input wrapper around `clarabel` for linear programs
/// `min c·x  s.t.  A_eq x = b_eq,  A_le x ≤ b_le`.
pub mod lp {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
        SolverStatus, SupportedConeT, ZeroConeT,
    };

    use crate::error::{Error, Result};

    /// A linear program under construction. Variables are free unless constrained.
    #[derive(Debug, Clone, PartialEq)]
    pub struct Lp {
        /// Number of variables.
        pub n: usize,
        /// Cost vector `c` (minimized).
        pub cost: Vec<f64>,
        eq_rows: Vec<(Vec<(usize, f64)>, f64)>,
        le_rows: Vec<(Vec<(usize, f64)>, f64)>,
        soc_rows: Vec<Vec<Vec<(usize, f64)>>>,
        tolerance: (f64, u32),
    }

    /// How an LP ended.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum LpStatus {
        /// Solved (possibly to reduced accuracy).
        Optimal,
        /// No feasible point (certificate from the solver).
        Infeasible,
        /// Unbounded objective.
        Unbounded,
    }

    /// The solution of an LP.
    #[derive(Debug, Clone, PartialEq)]
    pub struct LpSolution {
        /// Status.
        pub status: LpStatus,
        /// Primal solution (meaningful when optimal).
        pub x: Vec<f64>,
        /// Objective value `c·x`.
        pub objective: f64,
        /// Dual values of the equality rows, then of the inequality rows (clarabel's `z`).
        pub dual: Vec<f64>,
    }

    impl Lp {
        /// An LP in `n` variables with zero cost and no constraints.
        pub fn new(n: usize) -> Self {
            Lp {
                n,
                cost: vec![0.0; n],
                eq_rows: Vec::new(),
                le_rows: Vec::new(),
                soc_rows: Vec::new(),
                tolerance: (LP_TOL, LP_MAX_ITER),
            }
        }

        /// Adds a second-order cone `‖(r₁·x, …, r_k·x)‖ ≤ r₀·x` over the sparse rows
        /// `rows = [r₀, r₁, …]` (the program is then an SOCP).
        pub fn add_soc(&mut self, rows: Vec<Vec<(usize, f64)>>) {
            self.soc_rows.push(rows);
        }

        /// The gap and feasibility tolerance and the iteration cap of the first attempt
        /// (default [`LP_TOL`], [`LP_MAX_ITER`]; the retry uses clarabel's defaults).
        pub fn set_tolerance(&mut self, tol: f64, max_iter: u32) {
            self.tolerance = (tol, max_iter);
        }

        /// Adds `Σ a_j x_j = b` (sparse row of `(variable, coefficient)`).
        pub fn add_eq(&mut self, row: Vec<(usize, f64)>, b: f64) {
            self.eq_rows.push((row, b));
        }

        /// Adds `Σ a_j x_j ≤ b`.
        pub fn add_le(&mut self, row: Vec<(usize, f64)>, b: f64) {
            self.le_rows.push((row, b));
        }

        /// Adds `x_i ≥ 0`.
        pub fn nonneg(&mut self, i: usize) {
            self.add_le(vec![(i, -1.0)], 0.0);
        }

        /// Solves; `Optimal`, `Infeasible` and `Unbounded` are results, anything else
        /// (iteration limit, numerical trouble, even after a retry with the solver's default
        /// tolerances) is an [`Error::Numeric`] naming `routine`.
        pub fn solve(&self, routine: &'static str) -> Result<LpSolution> {
            match self.run(routine, true)? {
                Ok(s) => Ok(s),
                Err(first) => match self.run(routine, false)? {
                    Ok(s) => Ok(s),
                    Err(second) => Err(Error::numeric(
                        routine,
                        format!("LP solver stopped with status {first:?}, then {second:?}"),
                    )),
                },
            }
        }

        /// Solves an LP that is feasible and bounded by construction; any other status is
        /// an [`Error::Numeric`].
        pub fn solve_optimal(&self, routine: &'static str) -> Result<LpSolution> {
            let s = self.solve(routine)?;
            if s.status == LpStatus::Optimal {
                Ok(s)
            } else {
                Err(Error::numeric(
                    routine,
                    format!("LP reported {:?} for a feasible, bounded problem", s.status),
                ))
            }
        }

        fn run(
            &self,
            routine: &'static str,
            strict: bool,
        ) -> Result<std::result::Result<LpSolution, SolverStatus>> {
            let m = self.eq_rows.len()
                + self.le_rows.len()
                + self.soc_rows.iter().map(Vec::len).sum::<usize>();
            let (mut ri, mut ci, mut vs) = (Vec::new(), Vec::new(), Vec::new());
            let mut b = Vec::with_capacity(m);
            for (r, (row, rhs)) in self.eq_rows.iter().chain(self.le_rows.iter()).enumerate() {
                for &(j, a) in row {
                    if a != 0.0 {
                        ri.push(r);
                        ci.push(j);
                        vs.push(a);
                    }
                }
                b.push(*rhs);
            }
            // A cone's slack is s = b − A x = (r₀·x, r₁·x, …): A holds the rows negated.
            for row in self.soc_rows.iter().flatten() {
                let r = b.len();
                for &(j, a) in row {
                    if a != 0.0 {
                        ri.push(r);
                        ci.push(j);
                        vs.push(-a);
                    }
                }
                b.push(0.0);
            }
            let a = CscMatrix::new_from_triplets(m, self.n, ri, ci, vs);
            let p = CscMatrix::zeros((self.n, self.n));
            let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
            if !self.eq_rows.is_empty() {
                cones.push(ZeroConeT(self.eq_rows.len()));
            }
            if !self.le_rows.is_empty() {
                cones.push(NonnegativeConeT(self.le_rows.len()));
            }
            for c in &self.soc_rows {
                cones.push(SecondOrderConeT(c.len()));
            }
            let mut builder = DefaultSettingsBuilder::default();
            builder.verbose(false);
            if strict {
                let (tol, iters) = self.tolerance;
                builder
                    .max_iter(iters)
                    .tol_gap_abs(tol)
                    .tol_gap_rel(tol)
                    .tol_feas(tol);
            } else {
                builder.max_iter(4 * self.tolerance.1);
            }
            let settings = builder
                .build()
                .map_err(|e| Error::numeric(routine, format!("solver settings: {e:?}")))?;
            let mut solver = DefaultSolver::new(&p, &self.cost, &a, &b, &cones, settings)
                .map_err(|e| Error::numeric(routine, format!("solver setup: {e}")))?;
            solver.solve();
            let sol = &solver.solution;
            let status = match sol.status {
                SolverStatus::Solved | SolverStatus::AlmostSolved => LpStatus::Optimal,
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                    LpStatus::Infeasible
                }
                SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                    LpStatus::Unbounded
                }
                other => return Ok(Err(other)),
            };
            if !sol.x.iter().all(|v| v.is_finite()) {
                return Ok(Err(SolverStatus::NumericalError));
            }
            let x = sol.x.clone();
            let objective = self.cost.iter().zip(&x).map(|(c, x)| c * x).sum();
            Ok(Ok(LpSolution {
                status,
                x,
                objective,
                dual: sol.z.clone(),
            }))
        }
    }

    /// Iteration cap of the first LP attempt.
    pub const LP_MAX_ITER: u32 = 500;
    /// Gap and feasibility tolerance of the first LP attempt (clarabel's default is 1e-8).
    pub const LP_TOL: f64 = 1e-10;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(xs: &[f64]) -> DVector<f64> {
        DVector::from_column_slice(xs)
    }

    #[test]
    fn planar_square_of_four_is_in_closure() {
        // Positive spanning of ℝ² by the four axis directions.
        let ws = vec![
            v(&[1.0, 0.0]),
            v(&[-1.0, 0.0]),
            v(&[0.0, 1.0]),
            v(&[0.0, -1.0]),
        ];
        let r = closure_of(&ws, 2, 2, &ClosureOptions::default()).unwrap();
        assert!(r.in_closure && r.equilibrium);
        assert!((r.margin - 1.0).abs() < 1e-6, "{}", r.margin);
        assert!(r.twist.is_none());
    }

    #[test]
    fn missing_direction_gives_twist() {
        let ws = vec![v(&[1.0, 0.0]), v(&[-1.0, 0.0]), v(&[0.0, 1.0])];
        let r = closure_of(&ws, 2, 2, &ClosureOptions::default()).unwrap();
        assert!(!r.in_closure && r.equilibrium);
        let t = r.twist.unwrap();
        for w in &ws {
            assert!(t.dot(w) >= -1e-7);
        }
        // The only free motion is along +y: the finger pushing +y cannot stop it.
        assert!(t[0].abs() < 1e-6 && (t[1] - 1.0).abs() < 1e-6, "{t}");
    }

    #[test]
    fn one_sided_set_is_not_in_equilibrium() {
        let ws = vec![v(&[1.0, 0.2]), v(&[1.0, -0.3])];
        let r = closure_of(&ws, 2, 2, &ClosureOptions::default()).unwrap();
        assert!(!r.in_closure && !r.equilibrium);
    }

    #[test]
    fn bisense_line_plus_unisense_pair() {
        // Bisense along x; unisense ±y: lin(x) + pos(±y) = ℝ².
        let uni = vec![v(&[0.3, 1.0]), v(&[-0.2, -1.0])];
        let bi = vec![v(&[1.0, 0.0])];
        let r = closure_with_bisense(&uni, &bi, 2, 2, &ClosureOptions::default()).unwrap();
        assert!(r.in_closure);
        assert_eq!(r.dim, 1);
        let r2 = closure_with_bisense(&uni[..1], &bi, 2, 2, &ClosureOptions::default()).unwrap();
        assert!(!r2.in_closure);
        let t = r2.twist.unwrap();
        assert!(
            t[0].abs() < 1e-9,
            "twist must be orthogonal to the bisense wrench"
        );
    }
}
