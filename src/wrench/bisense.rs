//! Bisense (bilateral) wrenches and the projection π of §1.2.1.
//!
//! A grip with bisense wrenches `b_1..b_k` (any sign allowed) and unisense wrenches
//! `w_1..w_n` (non-negative coefficients) is a closure grip exactly when
//! `lin(b) + pos(w) = ℝ^d`, equivalently `0 ∈ int conv(π w_1, …, π w_n)` inside
//! `L^⊥`, where `L = lin(b)` and π is the orthogonal projection onto `L^⊥`.
//! [`project`] computes an orthonormal basis of `L^⊥` and the coordinates of the projected
//! unisense wrenches in it, so closure tests and measures can work in `L^⊥` directly.

use nalgebra::{DMatrix, DVector};

use super::tolerance::RANK_TOL;

/// The projection of unisense wrenches onto `L^⊥`.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    /// Orthonormal basis of `L^⊥` as the columns of a `d × d'` matrix (`d' = d − rank`).
    /// Deterministic: each column's largest-magnitude entry (the first on ties) is
    /// positive.
    pub basis: DMatrix<f64>,
    /// The projected unisense wrenches in that basis: `basisᵀ w_i ∈ ℝ^{d'}`.
    pub wrenches: Vec<DVector<f64>>,
    /// `rank = dim L`.
    pub rank: usize,
}

/// Projects `unisense` (in ℝ^`dim`) onto the orthogonal complement of `lin(bisense)`.
/// With no bisense wrenches the basis is the identity.
pub fn project(unisense: &[DVector<f64>], bisense: &[DVector<f64>], dim: usize) -> Projection {
    let basis = complement_basis(bisense, dim);
    let rank = dim - basis.ncols();
    let wrenches = unisense.iter().map(|w| basis.tr_mul(w)).collect();
    Projection {
        basis,
        wrenches,
        rank,
    }
}

/// Orthonormal basis of `lin(vectors)^⊥` in ℝ^`dim`.
pub fn complement_basis(vectors: &[DVector<f64>], dim: usize) -> DMatrix<f64> {
    let nonzero: Vec<&DVector<f64>> = vectors.iter().filter(|v| v.amax() > 0.0).collect();
    if nonzero.is_empty() {
        return DMatrix::identity(dim, dim);
    }
    let b = DMatrix::from_columns(&nonzero.iter().map(|v| (*v).clone()).collect::<Vec<_>>());
    let svd = b.svd(true, false);
    let Some(u) = svd.u else {
        return DMatrix::identity(dim, dim);
    };
    let smax = svd.singular_values.amax();
    let span: Vec<DVector<f64>> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > RANK_TOL * smax)
        .map(|i| u.column(i).into_owned())
        .collect();
    // Complete the span to a basis of ℝ^dim by Gram–Schmidt over the coordinate axes,
    // taking at each step the axis with the largest residual (stable and deterministic).
    let mut all = span.clone();
    let mut out = Vec::new();
    while all.len() < dim {
        let mut best: Option<DVector<f64>> = None;
        for j in 0..dim {
            let mut e = DVector::zeros(dim);
            e[j] = 1.0;
            let mut r = e;
            for _ in 0..2 {
                for q in &all {
                    let c = q.dot(&r);
                    r.axpy(-c, q, 1.0);
                }
            }
            if best.as_ref().is_none_or(|b| r.norm() > b.norm() + 1e-12) {
                best = Some(r);
            }
        }
        let Some(mut r) = best else { break };
        r /= r.norm();
        let imax = r.iamax();
        if r[imax] < 0.0 {
            r = -r;
        }
        all.push(r.clone());
        out.push(r);
    }
    if out.is_empty() {
        DMatrix::zeros(dim, 0)
    } else {
        DMatrix::from_columns(&out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn complement_is_orthonormal_and_orthogonal_to_span() {
        let bis = vec![
            DVector::from_column_slice(&[1.0, 1.0, 0.0, 0.0]),
            DVector::from_column_slice(&[2.0, 2.0, 0.0, 0.0]),
            DVector::from_column_slice(&[0.0, 0.0, 1.0, -1.0]),
        ];
        let b = complement_basis(&bis, 4);
        assert_eq!(b.ncols(), 2);
        let g = b.tr_mul(&b);
        assert!((g - DMatrix::identity(2, 2)).amax() < 1e-12);
        for v in &bis {
            assert!(b.tr_mul(v).amax() < 1e-12);
        }
    }

    #[test]
    fn projection_coordinates() {
        let uni = vec![DVector::from_column_slice(&[3.0, 4.0])];
        let p = project(&uni, &[DVector::from_column_slice(&[1.0, 0.0])], 2);
        assert_eq!(p.rank, 1);
        assert!((p.wrenches[0][0].abs() - 4.0).abs() < 1e-12);
        let p0 = project(&uni, &[], 2);
        assert_eq!(p0.rank, 0);
        assert_eq!(p0.wrenches[0], uni[0]);
    }
}
