//! Small dense linear-algebra helpers shared by the laws (crate-private).

use nalgebra::{DMatrix, SymmetricEigen};

/// Moore–Penrose pseudo-inverse `(c × r)` of an `r × c` matrix (`r ≥ c` in
/// practice), zeroing singular values below `rcond·σ_max`.
///
/// Full column rank (`σ_min > rcond·σ_max`): Householder QR, `pinv = R⁻¹Qᵀ`,
/// accurate to O(κε). Otherwise: the eigendecomposition of `AᵀA`
/// (`σᵢ² = λᵢ`), `pinv = V·diag(1/λᵢ)·Vᵀ·Aᵀ` over the kept `λᵢ`.
/// (nalgebra's `SVD::new` stops its iterations early: on a tall 2N×3
/// interaction block it came out 2e-8 relative off the least-squares answer.)
/// Returns `None` if the matrix is not finite.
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
    let ata = m.transpose() * m;
    let eig = SymmetricEigen::new(ata);
    let lmax = eig.eigenvalues.max();
    if !(lmax > 0.0) {
        return Some(DMatrix::zeros(c, r));
    }
    let lmin = eig.eigenvalues.min();
    let keep = rcond * rcond * lmax;
    if lmin > keep {
        let qr = m.clone().qr();
        let q = qr.q();
        let rr = qr.r();
        let qt = q.transpose();
        if let Some(p) = rr.solve_upper_triangular(&qt) {
            if p.iter().all(|v| v.is_finite()) {
                return Some(p);
            }
        }
    }
    let v = &eig.eigenvectors;
    let mut inner = DMatrix::zeros(c, c);
    for i in 0..c {
        let l = eig.eigenvalues[i];
        if l > keep {
            let vi = v.column(i);
            inner += (vi * vi.transpose()) / l;
        }
    }
    Some(inner * m.transpose())
}
