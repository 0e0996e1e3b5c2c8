//! The ellipsoid measure (§2.3): the ball measure maximized over the torque reference
//! point, `r* = sup_c ρ_ball(P_c)`, invariant under rigid motions of the part.
//!
//! ## Change of reference
//! Moving the torque reference of a body from `m` to `m + c` changes a wrench
//! `[f, τ]` (τ already divided by ℓ) into `[f, τ − c̃ × f]` with `c̃ = c/ℓ`; planar
//! `[f_x, f_y, τ]` becomes `[f_x, f_y, τ − (c̃_x f_y − c̃_y f_x)]`. This is the shear
//! `w_c = T(−c̃)·w` of §2.3.1. A facet `a·w ≤ b` of `P` with `a = [u, v]` becomes
//! `(T(c̃)ᵀa)·w_c ≤ b` with `T(c̃)ᵀa = [u − c̃ × v, v]` (planar `[u_x − v c̃_y,
//! u_y + v c̃_x, v]`), so `ρ_ball(P_c) = min_F b_F / |[u_F − c̃ × v_F, v_F]|`.
//!
//! ## The convex program
//! With `t = 1/r`, maximizing `r` is `minimize t` s.t. `|[u_F + V̂_F c̃, v_F]| / b_F ≤ t`
//! for every facet `F` (`V̂ c̃ = v × c̃`): one second-order cone per facet, linear in
//! `(t, c̃)` — the SOCP form of the thesis's convex constraints `r' ≥ aᵀQ_c⁻¹a / b²`
//! (§2.3.5, `r' = t²`), solved with clarabel. For assemblies each body has its own `c̃_i`
//! acting on its own block. `|c̃| ≤ ELLIPSOID_MAX_OFFSET` keeps early relaxations (and
//! optima that form a line, §2.3.6) bounded. The upper bound is `1/t_dual` from the
//! solver's dual objective, a valid bound on the relaxation up to the solver's tolerance.
//!
//! ## Cutting planes instead of all facets
//! `P`'s facets are never enumerated. Any direction `a` gives a valid halfspace
//! `a·w ≤ h_P(a)`, so the SOCP over the halfspaces found so far is a relaxation: its
//! value is an upper bound on `r*`. The engine run at the SOCP's `c` gives `ρ_ball(P_c)`
//! exactly, a lower bound, and its confirmed nearest facet (plus the normals of the facets
//! of its polytope near the minimum) are added as new cuts. Repeat until the bounds meet
//! to `ELLIPSOID_REL_GAP` (the upper bound is as accurate as the SOCP solver's tolerance).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SecondOrderConeT, SolverStatus,
};
use nalgebra::{DVector, Vector3};

use super::engine::{self, SupportSet};
use super::{
    Bounds, ForceModel, MeasureError, MeasureKind, MeasureOptions, MeasureResult, Target, Tolerance,
};
use crate::wrench::{Space, WrenchSystem};

/// Stop the cutting-plane loop when `(upper − lower) ≤ ELLIPSOID_REL_GAP · upper`.
pub const ELLIPSOID_REL_GAP: f64 = 1e-8;
/// Most cutting-plane rounds.
pub const ELLIPSOID_MAX_ROUNDS: usize = 80;
/// Most support queries of the engine over all cutting-plane rounds: where the SOCP's
/// reference points make the engine's runs long, the loop stops with certified bounds
/// rather than run on. (A planar 4-body layout in ℝ¹²: rounds 1–5 took 40–53 queries each
/// and reached a gap of 0.3 %, every later round 9,000–10,600, about 1.3 s, for a gap
/// that went from 0.13 % to 0.07 % over 75 rounds and 100 s.)
pub const ELLIPSOID_MAX_QUERIES: usize = 30_000;
/// Bound on `|c̃|` (in characteristic lengths) in the SOCP.
pub const ELLIPSOID_MAX_OFFSET: f64 = 1e4;
/// Cuts taken from each engine run: facets with key ≤ this factor × the minimum...
const CUT_FACTOR: f64 = 1.5;
/// ... at most this many.
const CUTS_PER_ROUND: usize = 48;

/// The ellipsoid measure's result.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipsoidResult {
    /// `r*` (lower = the exact ball measure at the returned reference; upper = the SOCP
    /// relaxation's value).
    pub bounds: Bounds,
    /// Force closure (independent of the reference point).
    pub closure: bool,
    /// Optimal offset `c̃_i = c_i / ℓ_i` of each body's torque reference, in
    /// characteristic lengths (2 coordinates planar, 3 spatial).
    pub reference_offset: Vec<Vec<f64>>,
    /// When not in closure: a separating direction.
    pub separating: Option<DVector<f64>>,
    /// What the caller should know about how the bounds were found (a solver that failed
    /// and the bound it cost).
    pub notes: Vec<String>,
}

fn comps(space: Space) -> usize {
    match space {
        Space::Planar => 2,
        Space::Spatial => 3,
    }
}

/// Maps a wrench (full space) to the frame with reference offsets `c` (flat, `comps`
/// per body): `τ ↦ τ − c̃ × f` per block.
pub fn shift_wrench(space: Space, w: &[f64], c: &[f64]) -> Vec<f64> {
    let b = space.block_dim();
    let p = comps(space);
    let mut out = w.to_vec();
    for (i, blk) in out.chunks_mut(b).enumerate() {
        let ci = &c[i * p..(i + 1) * p];
        match space {
            Space::Planar => blk[2] -= ci[0] * blk[1] - ci[1] * blk[0],
            Space::Spatial => {
                let (f0, f1, f2) = (blk[0], blk[1], blk[2]);
                blk[3] -= ci[1] * f2 - ci[2] * f1;
                blk[4] -= ci[2] * f0 - ci[0] * f2;
                blk[5] -= ci[0] * f1 - ci[1] * f0;
            }
        }
    }
    out
}

/// Maps a facet normal of `P_c` back to `P`'s frame: `a = T(c̃)ᵀ a_c`, per block
/// `[u_c + c̃ × v_c, v_c]`.
pub fn unshift_normal(space: Space, a: &[f64], c: &[f64]) -> Vec<f64> {
    let b = space.block_dim();
    let p = comps(space);
    let mut out = a.to_vec();
    for (i, blk) in out.chunks_mut(b).enumerate() {
        let ci = &c[i * p..(i + 1) * p];
        match space {
            Space::Planar => {
                // [u_x + v c̃_y, u_y − v c̃_x, v]
                let v = blk[2];
                blk[0] += v * ci[1];
                blk[1] -= v * ci[0];
            }
            Space::Spatial => {
                let (v0, v1, v2) = (blk[3], blk[4], blk[5]);
                blk[0] += ci[1] * v2 - ci[2] * v1;
                blk[1] += ci[2] * v0 - ci[0] * v2;
                blk[2] += ci[0] * v1 - ci[1] * v0;
            }
        }
    }
    out
}

/// The ball measure of `P` seen from reference offsets `c` (flat): `ρ_ball(P_c)`.
pub fn ball_at(set: &SupportSet, space: Space, c: &[f64], tol: &Tolerance) -> f64 {
    let s = set.map_points(|w| shift_wrench(space, w, c));
    engine::run(&s, &Target::Ball, tol, None).bounds.value
}

/// Tolerance of the SOCP's one retry after a numerical failure at 1e-12.
pub const SOCP_RETRY_TOL: f64 = 1e-9;
/// When the SOCP of [`ellipsoid_by_sections`] fails on every cut, it is retried on the
/// quarter nearest at the current offsets, at least this many.
pub const SOCP_RETRY_CUTS: usize = 64;

/// Solves the SOCP over halfspaces `a·w ≤ b` (original frame, `b > 0`): returns
/// `(r_upper, c̃)` — an upper bound on the largest ball radius over reference offsets for
/// this relaxation (`1/t` from the dual objective; +∞ when the solver did not finish)
/// and the solver's reference offsets.
pub fn solve_socp(
    cuts: &[(Vec<f64>, f64)],
    space: Space,
    bodies: usize,
) -> Result<(f64, Vec<f64>), MeasureError> {
    let b = space.block_dim();
    let p = comps(space);
    let d = b * bodies;
    let nc = p * bodies;
    let nv = 1 + nc;
    let (mut ri, mut ci, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut rhs = Vec::new();
    let mut cones = Vec::new();
    let mut row = 0;
    for (a, off) in cuts {
        if !(off.is_finite() && *off > 0.0) || a.len() != d {
            continue;
        }
        let s = 1.0 / off;
        // s_0 = t
        ri.push(row);
        ci.push(0);
        vals.push(-1.0);
        rhs.push(0.0);
        row += 1;
        for i in 0..bodies {
            let blk = &a[i * b..(i + 1) * b];
            let col = |k: usize| 1 + i * p + k;
            match space {
                Space::Planar => {
                    // [u_x − v c_y, u_y + v c_x, v] / off
                    let v = blk[2] * s;
                    // row x: u_x s − v c_y ; A = +v on c_y (since s_row = rhs − A x)
                    ri.push(row);
                    ci.push(col(1));
                    vals.push(v);
                    rhs.push(blk[0] * s);
                    ri.push(row + 1);
                    ci.push(col(0));
                    vals.push(-v);
                    rhs.push(blk[1] * s);
                    rhs.push(v);
                    row += 3;
                }
                Space::Spatial => {
                    // u − c × v = u + v × c = u + V̂ c, V̂ = skew(v)
                    let v = [blk[3] * s, blk[4] * s, blk[5] * s];
                    let vhat = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
                    for (r, vr) in vhat.iter().enumerate() {
                        for (k, &x) in vr.iter().enumerate() {
                            if x != 0.0 {
                                ri.push(row + r);
                                ci.push(col(k));
                                vals.push(-x);
                            }
                        }
                        rhs.push(blk[r] * s);
                    }
                    rhs.extend_from_slice(&v);
                    row += 6;
                }
            }
        }
        cones.push(SecondOrderConeT(1 + d));
    }
    if cones.is_empty() {
        return Err(MeasureError::Solver {
            routine: "ellipsoid SOCP",
            message: "no usable facet".into(),
        });
    }
    // Trust region |c̃| ≤ R.
    ri.push(row);
    ci.push(0);
    vals.push(0.0);
    rhs.push(ELLIPSOID_MAX_OFFSET);
    for k in 0..nc {
        ri.push(row + 1 + k);
        ci.push(1 + k);
        vals.push(-1.0);
        rhs.push(0.0);
    }
    row += 1 + nc;
    cones.push(SecondOrderConeT(1 + nc));
    let a = CscMatrix::new_from_triplets(row, nv, ri, ci, vals);
    let pm = CscMatrix::<f64>::zeros((nv, nv));
    let mut q = vec![0.0; nv];
    q[0] = 1.0;
    let err = |m: String| MeasureError::Solver {
        routine: "ellipsoid SOCP",
        message: m,
    };
    // Tight tolerances first; a numerical failure there (seen with a thousand cones in
    // ℝ^{18}) is retried once at SOCP_RETRY_TOL, whose dual bound is as valid to that
    // tolerance.
    let mut solver = None;
    for tol in [1e-12, SOCP_RETRY_TOL] {
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .tol_feas(tol)
            .max_iter(400)
            .build()
            .map_err(|e| err(format!("{e:?}")))?;
        let mut s = DefaultSolver::new(&pm, &q, &a, &rhs, &cones, settings)
            .map_err(|e| err(format!("{e:?}")))?;
        s.solve();
        let failed = matches!(s.solution.status, SolverStatus::NumericalError);
        solver = Some(s);
        if !failed {
            break;
        }
    }
    let Some(solver) = solver else {
        return Err(err("no solve".into()));
    };
    let sol = &solver.solution;
    let solved = matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    );
    if !solved
        && !matches!(
            sol.status,
            SolverStatus::InsufficientProgress | SolverStatus::MaxIterations
        )
    {
        return Err(err(format!("status {:?}", sol.status)));
    }
    let c: Vec<f64> = sol.x[1..].to_vec();
    if !c.iter().all(|v| v.is_finite()) {
        return Err(err("non-finite solution".into()));
    }
    // The dual objective bounds min t from below, so 1/t_dual bounds the relaxation's
    // radius from above (an unsolved run gives no bound).
    let t_dual = sol.obj_val_dual;
    let upper = if solved && t_dual.is_finite() && t_dual > 0.0 {
        1.0 / t_dual
    } else {
        f64::INFINITY
    };
    Ok((upper, c))
}

/// The ellipsoid measure of `P = set` for `bodies` bodies in `space` (cutting planes,
/// see the module docs).
pub fn ellipsoid_measure(
    set: &SupportSet,
    space: Space,
    bodies: usize,
    tol: &Tolerance,
) -> Result<EllipsoidResult, MeasureError> {
    let p = comps(space);
    let nc = p * bodies;
    let mut c = vec![0.0; nc];
    let exact = Tolerance {
        rel_gap: tol.rel_gap.min(1e-12),
        ..*tol
    };
    let mut cuts: Vec<(Vec<f64>, f64)> = Vec::new();
    let mut lower = 0.0;
    let mut best_c = c.clone();
    let mut upper = f64::INFINITY;
    let mut rounds = 0;
    let mut queries = 0;
    let mut notes = Vec::new();
    let gap = ELLIPSOID_REL_GAP.max(tol.rel_gap);
    while rounds < ELLIPSOID_MAX_ROUNDS {
        rounds += 1;
        let shifted = set.map_points(|w| shift_wrench(space, w, &c));
        let (r, near) = engine::run_collect(
            &shifted,
            &Target::Ball,
            &exact,
            None,
            Some((CUT_FACTOR, CUTS_PER_ROUND)),
        );
        if !r.closure {
            return Ok(EllipsoidResult {
                bounds: Bounds::new(0.0, 0.0, rounds, "socp-cutting-plane"),
                closure: false,
                reference_offset: vec![vec![0.0; p]; bodies],
                separating: r.separating,
                notes: Vec::new(),
            });
        }
        if r.bounds.value > lower {
            lower = r.bounds.value;
            best_c = c.clone();
        }
        let mut add = |a_c: &[f64]| {
            let h = shifted.support_value(a_c);
            let a = unshift_normal(space, a_c, &c);
            cuts.push((a, h));
        };
        if let Some(f) = &r.facet {
            add(f.normal.as_slice());
        }
        for a in &near {
            add(a.as_slice());
        }
        let (u, c_new) = solve_socp(&cuts, space, bodies)?;
        upper = upper.min(u);
        if upper - lower <= gap * upper {
            break;
        }
        queries += r.bounds.iterations;
        if queries >= ELLIPSOID_MAX_QUERIES {
            notes.push(format!(
                "the cutting planes stopped at their budget of {ELLIPSOID_MAX_QUERIES} \
                 support queries after {rounds} rounds"
            ));
            break;
        }
        if c_new
            .iter()
            .zip(&c)
            .all(|(a, b)| (a - b).abs() <= 1e-14 * (1.0 + b.abs()))
        {
            // The relaxation sits where we already are: no progress possible.
            break;
        }
        c = c_new;
    }
    let mut b = Bounds::new(lower, upper, rounds, "socp-cutting-plane");
    if b.upper - b.lower <= ELLIPSOID_REL_GAP * b.upper {
        b.exact = b.upper - b.lower <= super::EXACT_REL_GAP * b.upper;
    }
    Ok(EllipsoidResult {
        bounds: b,
        closure: true,
        reference_offset: best_c.chunks(p).map(|x| x.to_vec()).collect(),
        separating: None,
        notes,
    })
}

/// Bound on the rounds of [`ellipsoid_by_sections`] (each one set of axis rays, block
/// sections and dual ascents on `P_c`, 300–400 LPs in ℝ^{18}, and one SOCP).
pub const SECTIONS_MAX_ROUNDS: usize = 8;
/// [`ellipsoid_by_sections`] stops when its bounds meet to this relative gap, or when a
/// round moves neither bound by this relative amount.
pub const SECTIONS_REL_GAP: f64 = 1e-3;
/// Name of the method of [`ellipsoid_by_sections`] in [`Bounds::method`].
pub const SECTIONS_METHOD: &str = "socp-cutting-plane-on-block-sections";

/// The ellipsoid measure where the engine cannot run to exactness (ℝ^{6k}, `k ≥ 3`): the
/// cutting planes of [`ellipsoid_measure`] with the ball measure of `P_c` bracketed by the
/// LP bounds instead of the engine — the axis rays ([`super::cross`]) and the block
/// sections with their dual ascents ([`super::sections::section_bounds_and_duals`]).
///
/// - *Lower bound*: the best certified lower bound on `ρ_ball(P_c)` over the reference
///   offsets `c` tried (each `P_c` contains that ball, so `r* ≥` it); the offsets of the
///   best are returned.
/// - *Upper bound*: the SOCP over every cut found so far (every LP dual `y` of every round
///   is the halfspace `y·w_c ≤ h_{P_c}(y)`, mapped back to `P`'s frame) and the caller's
///   `cuts` (for example pure-force directions, which no reference offset changes): a
///   relaxation of `sup_c ρ_ball(P_c)` over `|c̃| ≤` [`ELLIPSOID_MAX_OFFSET`], so an upper
///   bound on `r*` to the solver's tolerance.
///
/// The next `c` is the SOCP's. Stops after `max_rounds` (1 to [`SECTIONS_MAX_ROUNDS`]), at
/// [`SECTIONS_REL_GAP`], when a round moves neither bound by that gap, or when the SOCP
/// stays where it is. `Ok(None)` when the sections do not apply (one body) or do not
/// enclose the origin at `c = 0` (closure is then the caller's to decide).
pub fn ellipsoid_by_sections(
    set: &SupportSet,
    space: Space,
    bodies: usize,
    mut cuts: Vec<(Vec<f64>, f64)>,
    max_rounds: usize,
) -> Result<Option<EllipsoidResult>, MeasureError> {
    use super::polytope::RayShooter;
    use super::{cross, sections};
    let p = comps(space);
    let block = space.block_dim();
    let mut c = vec![0.0; p * bodies];
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut upper = f64::INFINITY;
    let mut lps = 0;
    let mut rounds = 0;
    let mut notes = Vec::new();
    let max_rounds = max_rounds.clamp(1, SECTIONS_MAX_ROUNDS);
    while rounds < max_rounds {
        rounds += 1;
        // The first round's full dual ascent gives the cuts at the centroids; later
        // rounds ascend only from the sections' sign patterns.
        let starts = if rounds == 1 {
            sections::ASCENT_STARTS
        } else {
            0
        };
        let shifted = set.map_points(|w| shift_wrench(space, w, &c));
        let mut sh = RayShooter::new(&shifted);
        let axis = cross::axis_shots(&mut sh)?;
        let (sec, duals) =
            sections::section_bounds_and_duals(&mut sh, &axis, &Target::Ball, block, starts)?;
        lps += sh.lps();
        let at_c = match (sec, axis.bounds(&shifted, &Target::Ball)) {
            (Some(s), a) => Some(cross::tighten(s, a)),
            (None, a) => a,
        };
        let lower_c = at_c.as_ref().map_or(0.0, |b| b.lower);
        if rounds == 1 && lower_c <= 0.0 {
            return Ok(None);
        }
        let before = best.as_ref().map_or(0.0, |b| b.0);
        if lower_c > before {
            best = Some((lower_c, c.clone()));
        }
        for y in &duals {
            let n = y.norm();
            if !(n > 0.0 && n.is_finite()) {
                continue;
            }
            let a_c = y / n;
            let h = shifted.support_value(a_c.as_slice());
            if h > 0.0 && h.is_finite() {
                cuts.push((unshift_normal(space, a_c.as_slice(), &c), h));
            }
        }
        let solved = solve_socp(&cuts, space, bodies).or_else(|_| {
            // A numerical failure with many cones: retry on the cuts nearest at `c` (a
            // subset of valid halfspaces is still a relaxation).
            let minus: Vec<f64> = c.iter().map(|x| -x).collect();
            let mut keyed: Vec<(f64, usize)> = cuts
                .iter()
                .enumerate()
                .map(|(i, (a, h))| {
                    let a_c = unshift_normal(space, a, &minus);
                    let n = a_c.iter().map(|x| x * x).sum::<f64>().sqrt();
                    (h / n, i)
                })
                .collect();
            keyed.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let keep = (cuts.len() / 4).max(SOCP_RETRY_CUTS).min(cuts.len());
            let fewer: Vec<(Vec<f64>, f64)> = keyed[..keep]
                .iter()
                .map(|&(_, i)| cuts[i].clone())
                .collect();
            solve_socp(&fewer, space, bodies)
        });
        let (u, c_new) = match solved {
            Ok(x) => x,
            Err(e) => {
                // The cuts stay valid; only this round's relaxation is lost.
                notes.push(format!(
                    "the SOCP of round {rounds} failed ({e}); the upper bound is the earlier \
                     rounds' and the caller's"
                ));
                break;
            }
        };
        let upper_before = upper;
        upper = upper.min(u);
        let lower = best.as_ref().map_or(0.0, |b| b.0);
        // A round that moves neither bound by the gap ends the search.
        let stalled = lower <= before * (1.0 + SECTIONS_REL_GAP)
            && upper >= upper_before * (1.0 - SECTIONS_REL_GAP);
        let still = c_new
            .iter()
            .zip(&c)
            .all(|(a, b)| (a - b).abs() <= 1e-9 * (1.0 + b.abs()));
        if upper - lower <= SECTIONS_REL_GAP * upper || stalled || still {
            break;
        }
        c = c_new;
    }
    let (lower, best_c) = best.unwrap_or((0.0, vec![0.0; p * bodies]));
    Ok(Some(EllipsoidResult {
        bounds: Bounds::new(lower, upper.max(lower), lps, SECTIONS_METHOD),
        closure: true,
        reference_offset: best_c.chunks(p).map(|x| x.to_vec()).collect(),
        separating: None,
        notes,
    }))
}

/// Pure-force directions per body for the ellipsoid's upper bound: the 6 axes, the 12
/// face diagonals and the 8 corner diagonals of the cube.
fn force_directions() -> Vec<Vector3<f64>> {
    let mut v = Vec::new();
    for x in -1i32..=1 {
        for y in -1i32..=1 {
            for z in -1i32..=1 {
                if (x, y, z) != (0, 0, 0) {
                    v.push(Vector3::new(x as f64, y as f64, z as f64).normalize());
                }
            }
        }
    }
    v
}

/// Rounds of the high-dimensional ellipsoid's cutting planes
/// ([`ellipsoid_by_sections`]). One round — the LP bounds at the
/// centroids and one SOCP over their duals — takes the example assembly's upper bound from
/// 0.1871 (pure forces alone) to 0.1302 at the cost of the ball measure it replaces; each
/// further round costs about a second there (300–400 LPs) and moved the bounds by 1–2 %
/// (five rounds: [0.08935, 0.12742] against [0.08857, 0.13019]).
pub const HIGH_DIM_ELLIPSOID_ROUNDS: usize = 1;

/// How far the engine runs on the force projection of [`ellipsoid_high_dim`] (its upper
/// bound only is used).
const FORCE_PROJECTION_TOLERANCE: Tolerance = Tolerance {
    rel_gap: 1e-4,
    max_iterations: 4000,
    max_facets: crate::measure::engine::MAX_FACETS,
    refine_at_cap: true,
};

/// Above this dimension [`super::measure`] computes the ellipsoid measure with
/// [`ellipsoid_high_dim`] (ℝ^{18} and up: three or more spatial bodies).
pub const ENGINE_MAX_DIM: usize = 12;

/// The ellipsoid measure above [`ENGINE_MAX_DIM`] as honest bounds (the cutting-plane SOCP
/// of [`ellipsoid_measure`] runs dozens of engine runs, too slow in ℝ^{18} and up); the
/// plan's figure and `clampwise measure` both come from here. `set` is the support set
/// of `sys` under the options' force model.
///
/// - The cutting planes on the LP bounds
///   ([`ellipsoid_by_sections`]) give the *lower* bound, the best
///   certified ball measure over the reference points tried (those points are written),
///   and an *upper* bound, the SOCP relaxation over every supporting halfspace found.
/// - The smallest support `h_P(u)` over unit pure-force directions `u` (26 per body, and
///   the engine's on the projection of `P` on every body's forces) is a second upper
///   bound: a force-only direction does not change when the torque references move, so
///   it bounds the ball measure for every choice of reference points.
/// - When the sections do not apply, the lower bound is the ball measure at the
///   centroids (one admissible choice of reference points).
pub fn ellipsoid_high_dim(
    sys: &WrenchSystem,
    set: &SupportSet,
    opts: &MeasureOptions,
) -> Result<MeasureResult, MeasureError> {
    let model = opts.model.clone().unwrap_or(ForceModel::Sum);
    let b = sys.space.block_dim();
    // Force components per block (the first `comps` of each block).
    let nf = comps(sys.space);
    let mut upper = f64::INFINITY;
    let mut force_cuts = Vec::new();
    for j in 0..sys.bodies {
        for u in force_directions() {
            if nf == 2 && u.z != 0.0 {
                continue;
            }
            let u = if nf == 2 { u.normalize() } else { u };
            let mut a = vec![0.0; sys.dim];
            for (i, x) in u.iter().take(nf).enumerate() {
                a[j * b + i] = *x;
            }
            let h = set.support_value(&a);
            upper = upper.min(h);
            force_cuts.push((a, h));
        }
    }
    // The smallest support over *all* unit pure-force directions (every body's forces
    // at once) is the inradius of the projection of `P` on the force coordinates: the
    // engine there (ℝ^{3k}) gives supporting halfspaces of that projection, each one a
    // pure-force direction of `P` (its upper bound; a lower bound is not needed).
    let forces: Vec<usize> = (0..sys.bodies)
        .flat_map(|j| (0..nf).map(move |i| j * b + i))
        .collect();
    let projected: Vec<Vec<DVector<f64>>> = set
        .group_points()
        .iter()
        .map(|g| {
            g.iter()
                .map(|w| DVector::from_iterator(forces.len(), forces.iter().map(|&i| w[i])))
                .collect()
        })
        .collect();
    let on_forces = engine::run(
        &SupportSet::minkowski(&projected),
        &Target::Ball,
        &FORCE_PROJECTION_TOLERANCE,
        None,
    );
    if on_forces.closure && on_forces.bounds.upper.is_finite() {
        upper = upper.min(on_forces.bounds.upper);
    }
    let by_sections = ellipsoid_by_sections(
        set,
        sys.space,
        sys.bodies,
        force_cuts,
        HIGH_DIM_ELLIPSOID_ROUNDS,
    )?;
    let mut r = match by_sections {
        Some(e) => {
            // The SOCP's value bounds the maximum over reference points.
            upper = upper.min(e.bounds.upper);
            MeasureResult {
                kind: MeasureKind::Ellipsoid,
                force_model: model.name(),
                bounds: e.bounds,
                closure: e.closure,
                reference_offset: Some(e.reference_offset),
                separating: None,
                facet: None,
                notes: e.notes,
            }
        }
        None => {
            // The ball measure's upper bound holds at the centroids only: not used.
            let mut r = super::measure_on(MeasureKind::Ball, sys, set, opts)?;
            r.bounds.method = "ball-at-references-and-force-support";
            r.reference_offset = Some(vec![vec![0.0; nf]; sys.bodies]);
            r
        }
    };
    let lower = r.bounds.lower.max(0.0);
    let upper = upper.max(lower);
    r.bounds = Bounds::new(lower, upper, r.bounds.iterations, r.bounds.method);
    Ok(r)
}

/// The direct search stops when its certified bounds meet to this relative gap.
pub const SEARCH_REL_GAP: f64 = 1e-11;
/// Most ball-measure evaluations (engine runs) of the direct search.
pub const SEARCH_MAX_EVALUATIONS: usize = 5000;

/// What the direct search over reference points found.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// The best ball measure found: `ρ_ball(P_c)` at `reference_offset` (attained).
    pub lower: f64,
    /// Certified upper bound on `max ρ_ball(P_c)` over the search ball `|c̃| ≤ radius`
    /// (from the subgradient inequality of the convex `1/ρ`; +∞ when none was found).
    /// When the maximizer lies inside the ball (the usual case: the best point is well
    /// inside), this bounds the global `r*`.
    pub upper: f64,
    /// The best offsets found (flat, 2 planar or 3 spatial per body).
    pub reference_offset: Vec<f64>,
    /// Ball-measure evaluations used.
    pub evaluations: usize,
}

/// `ρ_ball(P_c)` at offsets `c` (flat) with `h = h_{P_c}(a)` and the gradient with
/// respect to `c̃` of `t(c̃') = |T(c̃')ᵀ a_P| / h`, where `a` is the unit normal of the
/// engine's nearest facet of `P_c` and `a_P` the same halfspace in `P`'s frame. Since
/// `a_P·w ≤ h` holds on `P`, `t ≤ 1/ρ_ball` everywhere and `t = 1/h` at `c`, so the gradient
/// is a subgradient certificate for the convex `1/ρ_ball`: `1/ρ_ball(c̃') ≥ 1/h + g·(c̃' − c̃)`.
/// `None` when not in closure.
pub fn ball_and_subgradient(
    set: &SupportSet,
    space: Space,
    c: &[f64],
    tol: &Tolerance,
) -> Option<(f64, f64, Vec<f64>)> {
    let shifted = set.map_points(|w| shift_wrench(space, w, c));
    let r = engine::run(&shifted, &Target::Ball, tol, None);
    if !r.closure {
        return None;
    }
    let facet = r.facet?;
    let a = facet.normal.as_slice();
    let h = shifted.support_value(a);
    if !(h > 0.0 && h.is_finite()) {
        return None;
    }
    let b = space.block_dim();
    let p = comps(space);
    let mut g = vec![0.0; c.len()];
    // |a| = 1; per block a = [w, v] with w = u − c̃ × v.
    for (blk, gi) in a.chunks(b).zip(g.chunks_mut(p)) {
        match space {
            Space::Planar => {
                // w = [u_x − v c̃_y, u_y + v c̃_x]: ∂|·|/∂c̃ = v [w_y, −w_x].
                let (wx, wy, v) = (blk[0], blk[1], blk[2]);
                gi[0] = v * wy / h;
                gi[1] = -v * wx / h;
            }
            Space::Spatial => {
                // ∂(u − c̃ × v)·δ = v × δ, so ∂|·|/∂c̃ = w × v.
                let (w, v) = (&blk[..3], &blk[3..]);
                gi[0] = (w[1] * v[2] - w[2] * v[1]) / h;
                gi[1] = (w[2] * v[0] - w[0] * v[2]) / h;
                gi[2] = (w[0] * v[1] - w[1] * v[0]) / h;
            }
        }
    }
    Some((r.bounds.value, h, g))
}

/// The slow twin of [`ellipsoid_measure`]: maximizes `ρ_ball(P_c)` directly over the
/// reference offsets `c̃` in the ball `|c̃| ≤ radius` (characteristic lengths), evaluating
/// the ball measure with the engine at each trial point. `1/ρ_ball` is convex in `c̃`
/// (a maximum of norms of affine maps, §2.3.5) but not smooth — its optimum usually sits on
/// a kink where several facets tie — so a grid or compass search stalls a few 1e-6 short.
/// Instead this is the classical (deep-cut) ellipsoid method of Shor and Nemirovski–Yudin
/// driven by the subgradient of [`ball_and_subgradient`]: it converges on non-smooth convex
/// functions at a fixed rate per evaluation and certifies its own gap, since every
/// evaluation gives `min 1/ρ ≥ 1/h − √(gᵀPg)` over the current ellipsoid `{x : (x −
/// c)ᵀP⁻¹(x − c) ≤ 1}`, which holds every maximizer in the starting ball. It shares no
/// code with the SOCP (no clarabel, no cut pool in wrench space). Stops at
/// [`SEARCH_REL_GAP`] or [`SEARCH_MAX_EVALUATIONS`].
pub fn ellipsoid_search(
    set: &SupportSet,
    space: Space,
    bodies: usize,
    radius: f64,
) -> SearchResult {
    let n = comps(space) * bodies;
    let tol = Tolerance::default();
    let nf = n as f64;
    let mut x = vec![0.0; n];
    let mut pm = vec![0.0; n * n];
    for i in 0..n {
        pm[i * n + i] = radius * radius;
    }
    let mut best = 0.0;
    let mut best_c = x.clone();
    // Lower bound on min 1/ρ over the ellipsoid, i.e. 1/upper.
    let mut inv_upper = f64::NEG_INFINITY;
    let mut evaluations = 0;
    let mut pg = vec![0.0; n];
    while evaluations < SEARCH_MAX_EVALUATIONS {
        evaluations += 1;
        let Some((rho, h, g)) = ball_and_subgradient(set, space, &x, &tol) else {
            // Closure does not depend on the reference point: no closure anywhere.
            break;
        };
        if rho > best {
            best = rho;
            best_c = x.clone();
        }
        for (i, o) in pg.iter_mut().enumerate() {
            *o = (0..n).map(|j| pm[i * n + j] * g[j]).sum();
        }
        let gpg: f64 = g.iter().zip(&pg).map(|(a, b)| a * b).sum();
        if gpg.is_nan() || gpg <= 0.0 {
            // Zero subgradient: x minimizes 1/ρ (or the ellipsoid has collapsed).
            if g.iter().all(|v| *v == 0.0) {
                inv_upper = inv_upper.max(1.0 / h);
            }
            break;
        }
        let sq = gpg.sqrt();
        inv_upper = inv_upper.max(1.0 / h - sq);
        let upper = if inv_upper > 0.0 {
            1.0 / inv_upper
        } else {
            f64::INFINITY
        };
        if upper.is_finite() && upper - best <= SEARCH_REL_GAP * upper {
            break;
        }
        // Deep cut: every maximizer y has g·(y − x) ≤ 1/best − 1/h = −α √(gᵀPg).
        let alpha = ((1.0 / h - 1.0 / best) / sq).clamp(0.0, 0.99);
        let tau = (1.0 + nf * alpha) / (nf + 1.0);
        let sigma = 2.0 * (1.0 + nf * alpha) / ((nf + 1.0) * (1.0 + alpha));
        let delta = nf * nf * (1.0 - alpha * alpha) / (nf * nf - 1.0);
        for (xi, pgi) in x.iter_mut().zip(&pg) {
            *xi -= tau * pgi / sq;
        }
        for i in 0..n {
            for j in 0..n {
                pm[i * n + j] = delta * (pm[i * n + j] - sigma * pg[i] * pg[j] / gpg);
            }
        }
        // Keep P symmetric against round-off.
        for i in 0..n {
            for j in 0..i {
                let m = 0.5 * (pm[i * n + j] + pm[j * n + i]);
                pm[i * n + j] = m;
                pm[j * n + i] = m;
            }
        }
    }
    SearchResult {
        lower: best,
        upper: if inv_upper > 0.0 {
            (1.0 / inv_upper).max(best)
        } else {
            f64::INFINITY
        },
        reference_offset: best_c,
        evaluations,
    }
}

/// [`ellipsoid_search`] as `(r*, c̃*)`.
pub fn ellipsoid_by_search(
    set: &SupportSet,
    space: Space,
    bodies: usize,
    radius: f64,
) -> (f64, Vec<f64>) {
    let r = ellipsoid_search(set, space, bodies, radius);
    (r.lower, r.reference_offset)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::ForceModel;
    use crate::wrench::{BodyFrame, Contact, FrictionOptions, WrenchSystem};
    use nalgebra::{Point3, Vector3};

    fn square_grasp(offset: Vector3<f64>) -> WrenchSystem {
        // Four frictionless fingers on a unit square's sides, off-centre (all four turn
        // the square the same way), plus two more to make it a closure grasp.
        let pts = [
            (Point3::new(0.3, -1.0, 0.0), Vector3::new(0.0, 1.0, 0.0)),
            (Point3::new(-0.3, 1.0, 0.0), Vector3::new(0.0, -1.0, 0.0)),
            (Point3::new(-1.0, -0.4, 0.0), Vector3::new(1.0, 0.0, 0.0)),
            (Point3::new(1.0, 0.4, 0.0), Vector3::new(-1.0, 0.0, 0.0)),
            (Point3::new(-1.0, 0.5, 0.0), Vector3::new(1.0, 0.0, 0.0)),
            (Point3::new(1.0, -0.2, 0.0), Vector3::new(-1.0, 0.0, 0.0)),
        ];
        let cs: Vec<Contact> = pts
            .iter()
            .map(|(p, n)| Contact::frictionless(p + offset, *n))
            .collect();
        WrenchSystem::new(
            Space::Planar,
            &cs,
            &[BodyFrame::default()],
            &FrictionOptions::default(),
        )
        .unwrap()
    }

    /// The cutting planes on the LP bounds bracket the exact ellipsoid measure (the
    /// engine's cutting planes, whose own bracket is used where 80 rounds do not close it)
    /// on random stacked assemblies of three planar bodies (ℝ⁹; in ℝ¹² the engine's
    /// cutting planes take minutes on such sets), its lower bound is attained at the offsets it
    /// returns, and more rounds only tighten it.
    #[test]
    fn the_sections_cutting_planes_bracket_the_exact_ellipsoid_measure() {
        use rand::SeedableRng;
        let mut checked = 0;
        for (space, k, n, seed) in [
            (Space::Planar, 3, 60, 1u64),
            (Space::Planar, 3, 60, 2),
            (Space::Planar, 3, 80, 3),
            (Space::Planar, 3, 80, 4),
        ] {
            let b = space.block_dim();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let set =
                SupportSet::hull(&crate::measure::testing::random_assembly(&mut rng, k, b, n));
            let exact = ellipsoid_measure(&set, space, k, &Tolerance::default()).unwrap();
            let one = ellipsoid_by_sections(&set, space, k, Vec::new(), 1).unwrap();
            let (Some(one), true) = (one, exact.closure) else {
                continue;
            };
            let three = ellipsoid_by_sections(&set, space, k, Vec::new(), 3)
                .unwrap()
                .unwrap();
            let (lo, hi) = (exact.bounds.lower, exact.bounds.upper);
            for r in [&one, &three] {
                let e = &r.bounds;
                assert!(
                    e.lower <= hi * (1.0 + 1e-7) && lo <= e.upper * (1.0 + 1e-7),
                    "{seed}: {e:?} against {:?}",
                    exact.bounds
                );
                assert!(
                    e.lower > 0.0 && e.lower <= e.upper && e.upper.is_finite(),
                    "{seed}: {e:?}"
                );
                let flat: Vec<f64> = r.reference_offset.concat();
                let at = ball_at(&set, space, &flat, &Tolerance::default());
                assert!(at >= e.lower * (1.0 - 1e-9), "{seed}: {at} < {e:?}");
            }
            assert!(three.bounds.lower >= one.bounds.lower, "{seed}");
            assert!(three.bounds.upper <= one.bounds.upper, "{seed}");
            checked += 1;
        }
        assert!(checked >= 3, "only {checked} cases in closure");
    }

    #[test]
    fn planar_socp_matches_search_and_is_translation_invariant() {
        let sys = square_grasp(Vector3::zeros());
        let set = SupportSet::from_system(&sys, &ForceModel::Sum).unwrap();
        let r = ellipsoid_measure(&set, Space::Planar, 1, &Tolerance::default()).unwrap();
        let b0 = ball_at(&set, Space::Planar, &[0.0, 0.0], &Tolerance::default());
        assert!(r.closure && b0 > 0.05, "{:?} {b0}", r.bounds);
        assert!(r.bounds.value > b0 * 1.005, "{:?} vs {b0}", r.bounds);
        let s = ellipsoid_search(&set, Space::Planar, 1, 2.0);
        assert!(
            (r.bounds.value - s.lower).abs() < 1e-8,
            "{:?} vs {s:?}",
            r.bounds
        );
        // The search's certified bracket holds the SOCP's attained value.
        assert!(
            s.lower <= s.upper && s.upper - s.lower <= 1e-9 * s.upper,
            "{s:?}"
        );
        assert!(
            r.bounds.value <= s.upper * (1.0 + 1e-10),
            "{:?} vs {s:?}",
            r.bounds
        );
        let moved = square_grasp(Vector3::new(3.0, -2.0, 0.0));
        let set2 = SupportSet::from_system(&moved, &ForceModel::Sum).unwrap();
        let r2 = ellipsoid_measure(&set2, Space::Planar, 1, &Tolerance::default()).unwrap();
        assert!((r.bounds.value - r2.bounds.value).abs() < 1e-7);
        // The optimal reference moved with the part is optimal for the moved part.
        let c1 = &r.reference_offset[0];
        let moved_c = [c1[0] + 3.0, c1[1] - 2.0];
        let at = ball_at(&set2, Space::Planar, &moved_c, &Tolerance::default());
        assert!((at - r.bounds.value).abs() < 1e-9, "{at} vs {:?}", r.bounds);
    }

    /// The subgradient of `t(c̃) = |T(c̃)ᵀa| / h` matches central differences, and the
    /// certificate `1/ρ(c̃') ≥ 1/h + g·(c̃' − c̃)` holds at other reference points.
    #[test]
    fn subgradient_matches_differences_and_certifies() {
        use rand::{Rng, SeedableRng};
        let sys = square_grasp(Vector3::new(0.2, -0.1, 0.0));
        let set = SupportSet::from_system(&sys, &ForceModel::Sum).unwrap();
        let tol = Tolerance::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..10 {
            let c = [rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)];
            let (rho, h, g) = ball_and_subgradient(&set, Space::Planar, &c, &tol).unwrap();
            assert!(rho > 0.0 && h >= rho * (1.0 - 1e-12) && h <= rho * (1.0 + 1e-9));
            // The halfspace in P's frame, then t at shifted points.
            let shifted = set.map_points(|w| shift_wrench(Space::Planar, w, &c));
            let r = engine::run(&shifted, &Target::Ball, &tol, None);
            let a_p = unshift_normal(Space::Planar, r.facet.unwrap().normal.as_slice(), &c);
            let t = |q: &[f64]| {
                let m: Vec<f64> = q.iter().map(|x| -x).collect();
                let a = unshift_normal(Space::Planar, &a_p, &m);
                a.iter().map(|x| x * x).sum::<f64>().sqrt() / h
            };
            assert!((t(&c) - 1.0 / h).abs() < 1e-12);
            for k in 0..2 {
                let e = 1e-6;
                let (mut p, mut m) = (c, c);
                p[k] += e;
                m[k] -= e;
                let fd = (t(&p) - t(&m)) / (2.0 * e);
                assert!(
                    (fd - g[k]).abs() < 1e-6 * (1.0 + g[k].abs()),
                    "{fd} vs {}",
                    g[k]
                );
            }
            for _ in 0..5 {
                let q = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
                let lin = 1.0 / h + g[0] * (q[0] - c[0]) + g[1] * (q[1] - c[1]);
                let at = ball_at(&set, Space::Planar, &q, &tol);
                assert!(1.0 / at >= lin - 1e-9, "1/ρ = {} < {lin}", 1.0 / at);
            }
        }
    }
}
