//! Bindings: the cyclic-shift search.

use fsvs_core::shift::{self as core, ShiftMethod};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::points;
use crate::errors::MapPyErr;

/// Result of :func:`estimate_shift`.
///
/// ``shift`` (int in [0, N)): ``desired[m]`` corresponds to ``current[(m + shift) % N]``,
/// i.e. ``numpy.roll(current, -shift, axis=0)`` is aligned with ``desired``.
/// ``offset`` (float): the sub-sample shift ``shift + delta``, ``|delta| <= 0.5``.
/// ``score`` in [0, 1] (1 = perfect). ``rotation_deg``: implied in-plane rotation, degrees.
/// ``ties``: how many local optima fitted as well as the best (1 for an asymmetric
/// shape, the number of twins of a symmetric one; the smallest rotation was taken).
#[pyclass(module = "fsvs", name = "ShiftEstimate", frozen, get_all, eq)]
#[derive(PartialEq)]
pub struct ShiftEstimate {
    /// Integer shift.
    pub shift: usize,
    /// Sub-sample shift.
    pub offset: f64,
    /// Score of the chosen shift.
    pub score: f64,
    /// Implied in-plane rotation, degrees.
    pub rotation_deg: f64,
    /// Number of tied optima (twins of a symmetric shape).
    pub ties: usize,
    /// Method name.
    pub method: String,
}

#[pymethods]
impl ShiftEstimate {
    /// All the fields as a dict ``{name: value}`` (arrays as numpy arrays).
    fn get_all<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        crate::convert::fields_dict(
            slf.as_any(),
            &["shift", "offset", "score", "rotation_deg", "ties", "method"],
        )
    }

    /// Rebuilds an estimate from its fields (for pickling).
    #[staticmethod]
    fn _rebuild(
        shift: usize,
        offset: f64,
        score: f64,
        rotation_deg: f64,
        ties: usize,
        method: String,
    ) -> Self {
        Self {
            shift,
            offset,
            score,
            rotation_deg,
            ties,
            method,
        }
    }

    /// Pickles by the fields (exact round trip).
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (usize, f64, f64, f64, usize, String))> {
        let e = slf.get();
        Ok((
            slf.get_type().getattr("_rebuild")?,
            (
                e.shift,
                e.offset,
                e.score,
                e.rotation_deg,
                e.ties,
                e.method.clone(),
            ),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "ShiftEstimate(shift={}, offset={:.4}, score={:.6}, rotation_deg={:.3}, ties={}, \
             method={:?})",
            self.shift, self.offset, self.score, self.rotation_deg, self.ties, self.method
        )
    }
}

impl ShiftEstimate {
    pub(crate) fn from_core(e: core::ShiftEstimate, method: ShiftMethod) -> Self {
        Self {
            shift: e.shift,
            offset: e.offset,
            score: e.score,
            rotation_deg: e.rotation.to_degrees(),
            ties: e.ties,
            method: method.name().to_string(),
        }
    }
}

/// Estimates the cyclic shift between two contours of the same length N (>= 8).
///
/// ``method``: ``"affine"`` (default; least-squares residual of the best 2x2 map,
/// exact for affine views and robust under perspective), ``"similarity"`` (complex
/// cross-correlation) or ``"phase"`` (phase-only correlation). All N shifts are scored
/// with FFTs in O(N log N). ``refine``: parabolic sub-sample offset. ``tie_tolerance``
/// (default 0.05, in [0, 1)): a relative band on the *unexplained* residual (``1 - score``;
/// ``1 - score**2`` for similarity): local optima whose residual is within
/// ``(1 + tie_tolerance)`` times the best one's (plus a rounding floor of 1e-10) tie, and
/// the one with the smallest implied in-plane rotation wins (symmetric shapes). Rectangles
/// and ellipses have affine twins that are not rigid: use ``"similarity"`` for them. See
/// ``docs/conventions.md``.
#[pyfunction]
#[pyo3(signature = (current, desired, method = String::from("affine"), refine = true, tie_tolerance = None), text_signature = "(current, desired, method='affine', refine=True, tie_tolerance=None)")]
pub fn estimate_shift(
    py: Python<'_>,
    current: &Bound<'_, PyAny>,
    desired: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::text::method)] method: String,
    #[pyo3(from_py_with = crate::convert::arg::flag::refine)] refine: bool,
    #[pyo3(from_py_with = crate::convert::arg::opt::tie_tolerance)] tie_tolerance: Option<f64>,
) -> PyResult<ShiftEstimate> {
    let m: ShiftMethod = method.parse().py_err()?;
    let c = points(current, "current")?;
    let d = points(desired, "desired")?;
    let e = crate::interrupt::detach(py, || {
        core::estimate_shift(&c, &d, m, refine, tie_tolerance)
    })?;
    Ok(ShiftEstimate::from_core(e, m))
}

/// The score of every cyclic shift, ``(N,)`` in [0, 1] (higher is better); for
/// ``affine`` it is ``1 - r(s)/||c~||^2`` with ``r(s)`` the least-squares residual.
#[pyfunction]
#[pyo3(signature = (current, desired, method = String::from("affine")), text_signature = "(current, desired, method='affine')")]
pub fn shift_scores<'py>(
    py: Python<'py>,
    current: &Bound<'py, PyAny>,
    desired: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::text::method)] method: String,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m: ShiftMethod = method.parse().py_err()?;
    let c = points(current, "current")?;
    let d = points(desired, "desired")?;
    let q = crate::interrupt::detach(py, || core::shift_scores(&c, &d, m))?;
    Ok(crate::convert::owned_vec_to_py(py, q))
}
