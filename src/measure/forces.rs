//! Force targets (§2.1.3, Theorem 2.1.1): finger forces that resist a given external
//! wrench within the force model.
//!
//! An external wrench `v` on the part is resisted when the fingers apply `−v`:
//! `Σ_ij f_ij w_ij = −v` with `f_ij ≥ 0` the coefficient of wrench `j` of contact `i`
//! (each `w_ij` is the wrench of a *unit* force, so `Σ_j f_ij` bounds the magnitude of
//! contact `i`'s force; for a frictionless contact it is the force). The force model bounds
//! the coefficients:
//! - `sum` (χ_con): `Σ_ij f_ij ≤ 1`;
//! - `max` (χ_max): `Σ_j f_ij ≤ 1` for every contact `i` (a frictional contact's cone
//!   wrenches share its force bound);
//! - `groups` (χ_hyb): `Σ_{i ∈ g} Σ_j f_ij ≤ 1` for every group `g`.
//!
//! [`force_targets`] solves the LP `min α` s.t. `Σ f_ij w_ij = −v`, every bounded sum
//! `≤ α`, `f ≥ 0`. The optimum `α*` is the scale of the load relative to the resistible
//! set: `v` is resistible exactly when `α* ≤ 1`, and otherwise `v/α*` is the largest
//! multiple of `v`'s direction that is resistible — `v` is outside the resistible set by
//! the factor `α*`. The forces reported are the LP's (they resist `v` itself, with bounded
//! sums equal to at most `α*`, i.e. they exceed the limits by `α*` when `α* > 1`). When no
//! non-negative combination gives `−v` (the grasp cannot resist that direction at all,
//! e.g. it is not in closure), the result says so with `resistible = false`.
//!
//! ## At most `d` non-zero forces under `sum`
//! Under `sum` the LP solution is reduced to a *basic* one by the Carathéodory step
//! ([`caratheodory_reduce`]): while the wrenches with non-zero coefficients are linearly
//! dependent, move along a null-space direction that does not increase the total until a
//! coefficient reaches zero. The result uses linearly independent wrenches, so at most `d`
//! coefficients are non-zero, with the same total or less.
//!
//! **What we guarantee.** Theorem 2.1.1 as printed asks for coefficients summing to
//! *exactly* 1 with at most `d` non-zero; that fails for the points `{−1, 1}` and `v = 0` in
//! ℝ¹ (it needs both points). We guarantee a total of **at most 1** (the minimal total, in
//! fact), the origin acting as a free point as in Theorem 1.4.3, with at most `d` non-zero
//! coefficients. For `v = 0` all forces are zero.
//!
//! Under `max` and `groups` the LP answer is returned as it is (the reduction step could
//! move load between bounded sums and break the limits).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::ForceModel;
use crate::error::{Error, Result};
use crate::wrench::closure::lp::{Lp, LpStatus};
use crate::wrench::WrenchSystem;

use crate::wrench::tolerance::RANK_TOL;
pub use crate::wrench::tolerance::{FEASIBLE_EPS, FORCE_EPS};

/// Finger forces that resist an external wrench.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForceTargetResult {
    /// Force model name: `sum`, `max`, `groups`.
    pub model: &'static str,
    /// True when the load is resistible within the force limits (`α* ≤ 1`).
    pub feasible: bool,
    /// True when some multiple of the load is resistible (`α*` exists).
    pub resistible: bool,
    /// Per contact, `Σ_j f_ij` (the force budget the contact uses; the force magnitude for
    /// a frictionless contact).
    pub forces: Vec<f64>,
    /// Per contact, the coefficient of each of its wrenches.
    pub coefficients: Vec<Vec<f64>>,
    /// Sum of all coefficients.
    pub total: f64,
    /// Largest per-contact force.
    pub max: f64,
    /// `α*`: the smallest scale of the force limits at which the load is resistible
    /// (`v/α*` lies on the boundary of the resistible set). `None` when not resistible.
    pub required_scale: Option<f64>,
    /// How far outside the resistible set: `max(1, α*)` — 1 when feasible, else the
    /// factor `α*`. `None` when no multiple of the load is resistible.
    pub excess: Option<f64>,
    /// Number of non-zero coefficients (≤ d under `sum`).
    pub nonzero: usize,
    /// Number of contacts with a non-zero force.
    pub active_contacts: usize,
    /// `|Σ f_ij w_ij + v|_∞` of the reported forces.
    pub residual: f64,
}

/// Force targets for the external wrench `external` acting on the part (see module docs).
pub fn force_targets(
    sys: &WrenchSystem,
    model: &ForceModel,
    external: &DVector<f64>,
) -> Result<ForceTargetResult> {
    force_targets_of(&sys.contacts, sys.dim, model, external)
}

/// [`force_targets`] for plain wrench lists: `contacts[i]` holds contact `i`'s wrenches in
/// ℝ^`dim` (any dimension, e.g. the ℝ¹ example of the module docs).
pub fn force_targets_of(
    contacts: &[Vec<DVector<f64>>],
    dim: usize,
    model: &ForceModel,
    external: &DVector<f64>,
) -> Result<ForceTargetResult> {
    let d = dim;
    if external.len() != d {
        return Err(Error::Usage(format!(
            "the external wrench has {} components; this grasp's wrench space has {d}",
            external.len()
        )));
    }
    if !external.iter().all(|x| x.is_finite()) {
        return Err(Error::Usage("the external wrench is not finite".into()));
    }
    for (i, c) in contacts.iter().enumerate() {
        for w in c {
            if w.len() != d || !w.iter().all(|x| x.is_finite()) {
                return Err(Error::Usage(format!(
                    "contact {i}: a wrench is not a finite vector of dimension {d}"
                )));
            }
        }
    }
    let ncontacts = contacts.len();
    let ws: Vec<&DVector<f64>> = contacts.iter().flatten().collect();
    let n = ws.len();
    // Which contact each wrench belongs to.
    let mut owner = Vec::with_capacity(n);
    for (i, c) in contacts.iter().enumerate() {
        owner.extend(std::iter::repeat_n(i, c.len()));
    }
    let groups: Vec<Vec<usize>> = match model {
        ForceModel::Sum => vec![(0..ncontacts).collect()],
        ForceModel::Max => (0..ncontacts).map(|i| vec![i]).collect(),
        ForceModel::Groups(g) => {
            check_groups(g, ncontacts)?;
            g.clone()
        }
    };
    let target = -external;
    let mut lambda = vec![0.0; n];
    let mut alpha = Some(0.0);
    if target.amax() > 0.0 {
        // Variables: f (n), α.
        let mut p = Lp::new(n + 1);
        p.cost[n] = 1.0;
        for j in 0..d {
            let row: Vec<(usize, f64)> = (0..n)
                .filter(|&i| ws[i][j] != 0.0)
                .map(|i| (i, ws[i][j]))
                .collect();
            p.add_eq(row, target[j]);
        }
        let mut contact_group = vec![usize::MAX; ncontacts];
        for (g, grp) in groups.iter().enumerate() {
            for &c in grp {
                contact_group[c] = g;
            }
        }
        for g in 0..groups.len() {
            let mut row: Vec<(usize, f64)> = (0..n)
                .filter(|&i| contact_group[owner[i]] == g)
                .map(|i| (i, 1.0))
                .collect();
            row.push((n, -1.0));
            p.add_le(row, 0.0);
        }
        for i in 0..n {
            p.nonneg(i);
        }
        let s = p.solve("force targets")?;
        match s.status {
            LpStatus::Optimal => {
                lambda = s.x[..n].iter().map(|x| x.max(0.0)).collect();
                alpha = Some(s.x[n].max(0.0));
            }
            LpStatus::Infeasible => alpha = None,
            LpStatus::Unbounded => {
                return Err(Error::numeric(
                    "force targets",
                    "LP reported an unbounded minimum of a non-negative objective",
                ))
            }
        }
        if alpha.is_some() && *model == ForceModel::Sum {
            let pts: Vec<DVector<f64>> = ws.iter().map(|w| (*w).clone()).collect();
            let big = lambda.iter().copied().fold(0.0, f64::max);
            for l in lambda.iter_mut() {
                if *l <= FORCE_EPS * big {
                    *l = 0.0;
                }
            }
            caratheodory_reduce(&pts, &mut lambda);
            refine(&pts, &mut lambda, &target);
        }
        if let Some(a) = alpha {
            // The reported scale: the bounded sums of the final forces (≥ the LP optimum
            // up to round-off).
            let sums = group_sums(&groups, &owner, &lambda, ncontacts);
            let used = sums.into_iter().fold(0.0, f64::max);
            alpha = Some(if used > 0.0 { used } else { a });
        }
    }
    let mut it = lambda.iter();
    let coefficients: Vec<Vec<f64>> = contacts
        .iter()
        .map(|c| it.by_ref().take(c.len()).copied().collect())
        .collect();
    let forces: Vec<f64> = coefficients.iter().map(|c| c.iter().sum()).collect();
    let mut sum = DVector::zeros(d);
    for (w, l) in ws.iter().zip(&lambda) {
        sum.axpy(*l, w, 1.0);
    }
    let residual = if alpha.is_some() {
        (sum + external).amax()
    } else {
        0.0
    };
    let feasible = alpha.is_some_and(|a| a <= 1.0 + FEASIBLE_EPS);
    Ok(ForceTargetResult {
        model: model.name(),
        feasible,
        resistible: alpha.is_some(),
        total: lambda.iter().sum(),
        max: forces.iter().copied().fold(0.0, f64::max),
        nonzero: lambda.iter().filter(|&&l| l > 0.0).count(),
        active_contacts: forces.iter().filter(|&&f| f > 0.0).count(),
        forces,
        coefficients,
        required_scale: alpha,
        excess: alpha.map(|a| a.max(1.0)),
        residual,
    })
}

fn group_sums(groups: &[Vec<usize>], owner: &[usize], lambda: &[f64], contacts: usize) -> Vec<f64> {
    let mut per_contact = vec![0.0; contacts];
    for (i, l) in lambda.iter().enumerate() {
        per_contact[owner[i]] += l;
    }
    groups
        .iter()
        .map(|g| g.iter().map(|&c| per_contact[c]).sum())
        .collect()
}

fn check_groups(groups: &[Vec<usize>], contacts: usize) -> Result<()> {
    let mut seen = vec![0usize; contacts];
    for g in groups {
        for &c in g {
            if c >= contacts {
                return Err(Error::Usage(format!(
                    "group contact index {c} out of range (there are {contacts} contacts)"
                )));
            }
            seen[c] += 1;
        }
    }
    if let Some(c) = seen.iter().position(|&s| s != 1) {
        return Err(Error::Usage(format!(
            "contact {c} appears in {} groups; groups must partition the contacts",
            seen[c]
        )));
    }
    Ok(())
}

/// The Carathéodory reduction step, repeated: given `λ ≥ 0`, changes it so that
/// `Σ λ_i p_i` is unchanged, `Σ λ_i` does not increase, and the points with `λ_i > 0` are
/// linearly independent (so at most `d` coefficients are non-zero). Returns the number of
/// non-zero coefficients.
pub fn caratheodory_reduce(points: &[DVector<f64>], lambda: &mut [f64]) -> usize {
    loop {
        let support: Vec<usize> = (0..lambda.len()).filter(|&i| lambda[i] > 0.0).collect();
        let s = support.len();
        if s == 0 {
            return 0;
        }
        let Some(mu) = null_vector(points, &support) else {
            return s;
        };
        // Orient μ so that Σμ ≥ 0: moving by −θμ then does not increase the total.
        let total: f64 = mu.iter().sum();
        let mu: Vec<f64> = if total < 0.0 {
            mu.iter().map(|x| -x).collect()
        } else {
            mu.iter().copied().collect()
        };
        let mut theta = f64::INFINITY;
        let mut hit = usize::MAX;
        for (k, &i) in support.iter().enumerate() {
            if mu[k] > 0.0 {
                let t = lambda[i] / mu[k];
                if t < theta {
                    theta = t;
                    hit = i;
                }
            }
        }
        if hit == usize::MAX {
            return s;
        }
        for (k, &i) in support.iter().enumerate() {
            lambda[i] = (lambda[i] - theta * mu[k]).max(0.0);
        }
        lambda[hit] = 0.0;
    }
}

/// A unit null vector of the columns `points[support]`, when they are dependent.
fn null_vector(points: &[DVector<f64>], support: &[usize]) -> Option<DVector<f64>> {
    let s = support.len();
    let d = points[support[0]].len();
    let rows = d.max(s);
    let mut m = DMatrix::zeros(rows, s);
    for (k, &i) in support.iter().enumerate() {
        m.view_mut((0, k), (d, 1)).copy_from(&points[i]);
    }
    let svd = m.svd(false, true);
    let vt = svd.v_t?;
    let sv = &svd.singular_values;
    let smax = sv.amax();
    let (imin, smin) =
        sv.iter().enumerate().fold(
            (0, f64::INFINITY),
            |acc, (i, &x)| if x < acc.1 { (i, x) } else { acc },
        );
    if s > d || smin <= RANK_TOL * smax {
        Some(vt.row(imin).transpose().into_owned())
    } else {
        None
    }
}

/// Least-squares polish of the non-zero coefficients so that the equation holds to
/// round-off; kept only when it stays non-negative and does not increase the total by
/// more than round-off.
fn refine(points: &[DVector<f64>], lambda: &mut [f64], target: &DVector<f64>) {
    let support: Vec<usize> = (0..lambda.len()).filter(|&i| lambda[i] > 0.0).collect();
    if support.is_empty() {
        return;
    }
    let d = target.len();
    let mut m = DMatrix::zeros(d, support.len());
    for (k, &i) in support.iter().enumerate() {
        m.column_mut(k).copy_from(&points[i]);
    }
    let svd = m.svd(true, true);
    let Ok(x) = svd.solve(target, RANK_TOL * svd.singular_values.amax()) else {
        return;
    };
    let old: f64 = support.iter().map(|&i| lambda[i]).sum();
    let new: f64 = x.iter().sum();
    if x.iter().all(|&v| v > 0.0) && new <= old * (1.0 + 1e-9) + 1e-15 {
        for (k, &i) in support.iter().enumerate() {
            lambda[i] = x[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn reduction_keeps_combination_and_bounds_support() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for d in 1..=6 {
            for _ in 0..20 {
                let n = d + 1 + rng.random_range(0..10);
                let pts: Vec<DVector<f64>> = crate::measure::testing::random_points(&mut rng, n, d);
                let mut lambda: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..1.0)).collect();
                let before: f64 = lambda.iter().sum();
                let x: DVector<f64> = pts
                    .iter()
                    .zip(&lambda)
                    .fold(DVector::zeros(d), |acc, (p, l)| acc + p * *l);
                let nz = caratheodory_reduce(&pts, &mut lambda);
                assert!(nz <= d, "{nz} > {d}");
                assert!(lambda.iter().all(|&l| l >= 0.0));
                let after: f64 = lambda.iter().sum();
                assert!(after <= before + 1e-12);
                let y: DVector<f64> = pts
                    .iter()
                    .zip(&lambda)
                    .fold(DVector::zeros(d), |acc, (p, l)| acc + p * *l);
                assert!((x - y).amax() < 1e-9);
            }
        }
    }

    #[test]
    fn reduction_of_the_theorem_counterexample() {
        // {−1, 1} in ℝ¹ with v = 0: λ = (½, ½) reduces to all zero (total ≤ 1 kept).
        let pts = vec![
            DVector::from_element(1, -1.0),
            DVector::from_element(1, 1.0),
        ];
        let mut lambda = vec![0.5, 0.5];
        assert_eq!(caratheodory_reduce(&pts, &mut lambda), 0);
        assert_eq!(lambda, vec![0.0, 0.0]);
    }
}
