//! Small dense linear-algebra helpers shared by the laws (crate-private).

use nalgebra::DMatrix;

/// Thin SVD `A = U·diag(σ)·Vᵀ` of an `r × c` matrix with `r ≥ c` by one-sided
/// Jacobi rotations (Hestenes): columns are rotated pairwise until orthogonal;
/// then `σ_j = ‖a_j‖`, `u_j = a_j/σ_j`. Accurate to high relative precision in
/// every singular value, including the small ones (which nalgebra's `SVD::new`
/// is not: it stops early, and on a tall 2N×3 interaction block its
/// least-squares answer was 2e-8 relative off; an eigendecomposition of `AᵀA`
/// squares the condition number). Returns `(U·diag(σ), σ, V)`.
fn jacobi_svd(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>, DMatrix<f64>) {
    let (r, c) = a.shape();
    let mut w = a.clone();
    let mut v = DMatrix::<f64>::identity(c, c);
    for _sweep in 0..60 {
        let mut rotated = false;
        for p in 0..c {
            for q in (p + 1)..c {
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                for i in 0..r {
                    let (x, y) = (w[(i, p)], w[(i, q)]);
                    alpha += x * x;
                    beta += y * y;
                    gamma += x * y;
                }
                if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let t = if zeta == 0.0 { 1.0 } else { t };
                let cs = 1.0 / (1.0 + t * t).sqrt();
                let sn = cs * t;
                for i in 0..r {
                    let (x, y) = (w[(i, p)], w[(i, q)]);
                    w[(i, p)] = cs * x - sn * y;
                    w[(i, q)] = sn * x + cs * y;
                }
                for i in 0..c {
                    let (x, y) = (v[(i, p)], v[(i, q)]);
                    v[(i, p)] = cs * x - sn * y;
                    v[(i, q)] = sn * x + cs * y;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let sigma = (0..c).map(|j| w.column(j).norm()).collect();
    (w, sigma, v)
}

/// Moore–Penrose pseudo-inverse `(c × r)` of an `r × c` matrix, zeroing
/// singular values below `rcond·σ_max`: `A⁺ = V·diag(1/σ)·Uᵀ` from the Jacobi
/// SVD above. Returns `None` if the matrix is not finite.
pub(crate) fn pinv(m: &DMatrix<f64>, rcond: f64) -> Option<DMatrix<f64>> {
    if m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let (r, c) = m.shape();
    if r == 0 || c == 0 {
        return Some(DMatrix::zeros(c, r));
    }
    if r < c {
        return pinv(&m.transpose(), rcond).map(|p| p.transpose());
    }
    let (us, sigma, v) = jacobi_svd(m);
    let smax = sigma.iter().copied().fold(0.0, f64::max);
    let mut out = DMatrix::zeros(c, r);
    if !(smax > 0.0) {
        return Some(out);
    }
    for (j, &s) in sigma.iter().enumerate() {
        if s > rcond * smax {
            // (U·Σ)_j / σ² = u_j / σ
            let inv = 1.0 / (s * s);
            for col in 0..r {
                let uj = us[(col, j)] * inv;
                for row in 0..c {
                    out[(row, col)] += v[(row, j)] * uj;
                }
            }
        }
    }
    if out.iter().all(|x| x.is_finite()) {
        Some(out)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinv_of_rank_deficient_matrix() {
        // A = U diag(1, .5, .3, .1, 1e-5, 0) Vᵀ from orthonormal U, V (Gram–Schmidt of fixed data)
        let (r, c) = (20, 6);
        let mut u = DMatrix::from_fn(r, c, |i, j| {
            ((i * 7 + j * 13) % 11) as f64 - 5.0 + 0.1 * j as f64
        });
        let mut v = DMatrix::from_fn(c, c, |i, j| {
            ((i * 5 + j * 3) % 7) as f64 - 3.0 + 0.01 * (i + j) as f64
        });
        for m in [&mut u, &mut v] {
            for j in 0..m.ncols() {
                for k in 0..j {
                    let d = m.column(j).dot(&m.column(k));
                    let ck = m.column(k).into_owned();
                    let mut cj = m.column_mut(j);
                    cj -= ck * d;
                }
                let nrm = m.column(j).norm();
                m.column_mut(j).scale_mut(1.0 / nrm);
            }
        }
        let s = [1.0, 0.5, 0.3, 0.1, 1e-5, 0.0];
        let a = &u * DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&s)) * v.transpose();
        let expect = {
            let si: Vec<f64> = s
                .iter()
                .map(|&x| if x > 1e-6 { 1.0 / x } else { 0.0 })
                .collect();
            &v * DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&si)) * u.transpose()
        };
        let got = pinv(&a, 1e-6).unwrap_or_else(|| DMatrix::zeros(c, r));
        let err = (&got - &expect).amax() / expect.amax();
        assert!(err < 1e-9, "relative error {err}");
    }
}
