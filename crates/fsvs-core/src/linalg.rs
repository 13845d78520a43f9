//! Small dense linear-algebra helpers shared by the laws (crate-private).

use nalgebra::{DMatrix, SVD};

/// Moore–Penrose pseudo-inverse by SVD, zeroing singular values below
/// `rcond·σ_max`. Returns `None` if the SVD fails or the matrix is not finite.
pub(crate) fn pinv(m: &DMatrix<f64>, rcond: f64) -> Option<DMatrix<f64>> {
    if m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let (r, c) = m.shape();
    if r == 0 || c == 0 {
        return Some(DMatrix::zeros(c, r));
    }
    let svd = SVD::new(m.clone(), true, true);
    let smax = svd.singular_values.max();
    if smax == 0.0 {
        return Some(DMatrix::zeros(c, r));
    }
    let eps = rcond * smax;
    let u = svd.u.as_ref()?;
    let vt = svd.v_t.as_ref()?;
    let k = svd.singular_values.len();
    let mut out = DMatrix::zeros(c, r);
    for i in 0..k {
        let s = svd.singular_values[i];
        if s > eps {
            let vi = vt.row(i).transpose();
            let ui = u.column(i).transpose();
            out += (vi * ui) / s;
        }
    }
    Some(out)
}
