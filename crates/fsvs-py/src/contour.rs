//! Bindings: contours and Fourier descriptors.

use fsvs_core::{contour, descriptors};
use num_complex::Complex64;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{points_to_py, vec_to_py};
use crate::errors::{ContourError, MapPyErr};

/// Fourier descriptors ``Z_k = sum_n (x_n + i y_n) exp(-2 pi i k n / N)``.
///
/// ``points``: ``(N, 2)`` (N >= 8, finite). Returns ``(N,)`` complex128, equal to
/// ``numpy.fft.fft(x + 1j*y)``; index k is the signed frequency k for k <= N/2, k - N above.
#[pyfunction]
pub fn fourier_descriptors<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let p = crate::convert::points(points, "points")?;
    let d = crate::interrupt::detach(py, || descriptors::fourier_descriptors(&p))?;
    Ok(PyArray1::from_vec(py, d))
}

/// The contour ``(N, 2)`` from its descriptors ``(N,)`` (inverse DFT with the 1/N factor).
#[pyfunction]
pub fn inverse_fourier_descriptors<'py>(
    py: Python<'py>,
    descriptors: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let d = crate::convert::complex_vector(descriptors, "descriptors")?;
    let p = crate::interrupt::detach(py, || descriptors::inverse_fourier_descriptors(&d))?;
    points_to_py(py, &p)
}

/// ``n`` points uniformly spaced in arc length along the closed polyline ``points``
/// (``(M, 2)``, M >= 8), starting at ``points[0]``. Returns ``(n, 2)``; n >= 8.
#[pyfunction]
pub fn resample_contour<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    n: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = crate::convert::count(n, "n", ContourError::new_err)?;
    if n < contour::MIN_POINTS {
        return Err(crate::errors::raise::<ContourError>(
            format!("n must be at least {} points, got {n}", contour::MIN_POINTS),
            Some("n"),
        ));
    }
    let p = crate::convert::points(points, "points")?;
    let out = crate::interrupt::detach(py, || contour::resample(&p, n))?;
    points_to_py(py, &out)
}

/// Signed shoelace area ``A = 1/2 sum (x_n y_{n+1} - x_{n+1} y_n)`` (units of the
/// coordinates squared); positive is the canonical orientation. Validates the contour.
#[pyfunction]
pub fn contour_area(points: &Bound<'_, PyAny>) -> PyResult<f64> {
    let p = crate::convert::points(points, "points")?;
    contour::validate(&p, "points").py_err()
}

/// Area centroid ``(2,)`` of the closed polygon ``(N, 2)``.
#[pyfunction]
pub fn contour_centroid<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = crate::convert::points(points, "points")?;
    let c = contour::centroid(&p).py_err()?;
    Ok(vec_to_py(py, &c))
}

/// The contour in canonical orientation (positive shoelace area); a negative one is
/// reversed keeping its first point: ``[p0, p_{N-1}, ..., p1]``.
#[pyfunction]
pub fn orient_contour<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = crate::convert::points(points, "points")?;
    let out = contour::orient(&p).py_err()?;
    points_to_py(py, &out)
}

/// The contour moved along itself by ``delta`` samples by exact band-limited
/// interpolation (its DFT times ``exp(2 pi i k delta / N)``): ``out[m] = z(m + delta)``.
/// ``delta = 1`` equals ``numpy.roll(points, -1, axis=0)``.
#[pyfunction]
pub fn fractional_shift<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::delta)] delta: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = crate::convert::points(points, "points")?;
    let out = crate::interrupt::detach(py, || descriptors::fractional_shift(&p, delta))?;
    points_to_py(py, &out)
}
