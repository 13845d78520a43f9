//! Bindings: image moments, the Tahri–Chaumette features and the moment law.

use fsvs_core::laws::{self as core, MomentsOptions};
use fsvs_core::moments::{self as cm, Plane};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{matrix_to_py, points, vec_to_py};
use crate::errors::{tag, MapPyErr, MomentError};
use crate::servo::law_pymethods;

fn plane(p: Option<(f64, f64, f64)>) -> Option<Plane> {
    p.map(|(a, b, c)| Plane { a, b, c })
}

/// Invariant names → indices into `INVARIANT_NAMES`.
fn invariant_pair(names: Option<(String, String)>) -> PyResult<Option<[usize; 2]>> {
    tag("invariants", invariant_indices(names))
}

fn invariant_indices(names: Option<(String, String)>) -> PyResult<Option<[usize; 2]>> {
    let Some((a, b)) = names else {
        return Ok(None);
    };
    let find = |n: &str| {
        cm::INVARIANT_NAMES
            .iter()
            .position(|k| *k == n)
            .ok_or_else(|| {
                MomentError::new_err(format!(
                    "invariants: unknown invariant {n:?}; expected two of {}",
                    cm::INVARIANT_NAMES.join(", ")
                ))
            })
    };
    let pair = [find(&a)?, find(&b)?];
    if pair[0] == pair[1] {
        return Err(MomentError::new_err(format!(
            "invariants: expected two different invariants, got {a:?} twice"
        )));
    }
    Ok(Some(pair))
}

fn invariant_names(pair: [usize; 2]) -> (&'static str, &'static str) {
    (cm::INVARIANT_NAMES[pair[0]], cm::INVARIANT_NAMES[pair[1]])
}

/// Raw moments ``m_ij = integral of x^i y^j`` of the region bounded by the closed
/// polygon ``points`` ``(N, 2)`` (normalized coordinates), for ``i + j <= order``
/// (at most 8). Returns an ``(order+1, order+1)`` array ``m[i, j]`` (zero for
/// ``i + j > order``); exact for the polygon, independent of its starting point
/// and orientation (``m[0, 0] > 0``).
#[pyfunction]
#[pyo3(signature = (points, order = 3))]
pub fn polygon_moments<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    order: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = crate::convert::points(points, "points")?;
    let m = crate::interrupt::detach(py, || cm::polygon_moments(&p, order))?;
    let w = order + 1;
    let rows: Vec<Vec<f64>> = (0..w).map(|i| m[i * w..(i + 1) * w].to_vec()).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| MomentError::new_err(e.to_string()))
}

/// The moment features ``s = (xn, yn, an, c_i, c_j, alpha)`` of the region bounded by
/// ``points`` and their interaction matrix ``L_s`` ``(6, 6)`` (rows: features,
/// columns: ``vx, vy, vz, wx, wy, wz``).
///
/// ``desired_area``: the region's area ``a*`` at the goal (normalized units^2);
/// ``depth``: the goal depth ``Z*`` (metres), so ``an = Z* sqrt(a*/a)``;
/// ``plane``: the current object plane ``(A, B, C)`` with ``1/Z = A x + B y + C``
/// (1/m; default: parallel to the image at ``depth``); ``invariants``: the names of
/// the two out-of-plane invariants (``r1, r2, c30, c21, c40, c31, c22, sx, sy, ux,
/// uy``); ``alpha_frequency``: ``f`` of ``alpha = arg(C_f0)/f`` (2..6). Defaults: the
/// features that the region's symmetry calls for (``c30, c21`` with ``f = 2``; ``sx, sy``
/// for a centrally symmetric region; ``ux, uy`` and the lowest non-vanishing ``f >= 3``
/// for an n-fold symmetric one). Returns ``(s, L, invariants, alpha_frequency)``.
#[pyfunction]
#[pyo3(signature = (points, desired_area, depth, plane = None, invariants = None, alpha_frequency = None))]
#[allow(clippy::type_complexity)]
pub fn moment_features<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::desired_area)] desired_area: f64,
    #[pyo3(from_py_with = crate::convert::arg::depth)] depth: f64,
    #[pyo3(from_py_with = crate::convert::arg::moment_plane::plane)] plane: Option<(f64, f64, f64)>,
    invariants: Option<(String, String)>,
    alpha_frequency: Option<&Bound<'py, PyAny>>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    (&'static str, &'static str),
    usize,
)> {
    let p = crate::convert::points(points, "points")?;
    let pl = match plane {
        Some((a, b, c)) => Plane { a, b, c },
        None => Plane::parallel(depth).py_err()?,
    };
    let pair = invariant_pair(invariants)?;
    let alpha_frequency =
        crate::convert::opt_count(alpha_frequency, "alpha_frequency", MomentError::new_err)?;
    let f = crate::interrupt::detach(py, || {
        let (pair, freq) = match (pair, alpha_frequency) {
            (Some(given), Some(freq)) => (given, freq),
            (given, freq) => {
                let (default_pair, default_freq) = cm::default_features(&p)?;
                (given.unwrap_or(default_pair), freq.unwrap_or(default_freq))
            }
        };
        cm::moment_features(&p, &pl, desired_area, depth, pair, freq)
    })?;
    Ok((
        vec_to_py(py, &f.values),
        matrix_to_py(py, &f.interaction)?,
        invariant_names(f.invariants),
        f.alpha_frequency,
    ))
}

/// Image-moment servoing (Tahri & Chaumette 2005): ``v = -gain * pinv(L) @ (s - s*)``
/// with ``s = (xn, yn, an, c_i, c_j, alpha)`` from the region the contour bounds. Needs
/// no point correspondence (any start, orientation or number of points).
///
/// ``desired``: the goal contour ``(N, 2)`` (normalized); ``depth``: goal depth Z*
/// (metres, object plane parallel to the image unless ``desired_plane = (A, B, C)``);
/// ``interaction``: ``"desired"`` (``L_s*``, default), ``"current"`` or ``"mean"``
/// (these need the current plane in ``velocity``); ``dof``: actuated axes.
/// ``invariants``: the two out-of-plane invariants by name (default: the normalized
/// third-order invariants ``("c30", "c21")``; ViSP's ``("sx", "sy")`` when the goal region is
/// centrally symmetric; ``("ux", "uy")`` with alpha from ``C_f0``, ``f >= 3``, for an
/// n-fold symmetric one, such as a 5-petal flower). A target without
/// orientation (a circle) has no ``alpha``: a :class:`MomentError` says so.
///
/// Calls on one law from several threads run one at a time; ``copy.deepcopy``
/// copies its state, ``pickle`` rebuilds it from its constructor arguments and
/// current gain (see ``docs/reliability.md``).
#[pyclass(module = "fsvs", name = "MomentsServo", frozen)]
pub struct MomentsServo {
    inner: crate::servo::Shared<core::MomentsServo>,
    ctor: crate::servo::Ctor,
}

law_pymethods! {
    MomentsServo,
    error_rms = "RMS of the feature error of the last call (mixed units: m and rad; for display).";

    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, interaction = String::from("desired"), dof = None, desired_plane = None, invariants = None, rcond = 1e-6), text_signature = "(desired, depth, gain=0.5, interaction='desired', dof=None, desired_plane=None, invariants=None, rcond=1e-6)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        desired: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::arg::depth)] depth: f64,
        #[pyo3(from_py_with = crate::convert::arg::gain)] gain: f64,
        #[pyo3(from_py_with = crate::convert::arg::text::interaction)] interaction: String,
        dof: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::moment_plane::desired_plane)] desired_plane: Option<(f64, f64, f64)>,
        invariants: Option<(String, String)>,
        #[pyo3(from_py_with = crate::convert::arg::rcond)] rcond: f64,
    ) -> PyResult<Self> {
        let ctor = crate::servo::ctor!(py; desired, depth, gain, interaction, dof, desired_plane, invariants, rcond);
        let mode = crate::laws::interaction(&interaction)?;
        let d = points(desired, "desired")?;
        let mask = crate::convert::dof_list(dof)?;
        let pair = invariant_pair(invariants)?;
        let opts = MomentsOptions {
            servo: crate::laws::servo_options(gain, None, mode, mask, rcond),
            desired_plane: plane(desired_plane),
            invariants: pair,
        };
        Ok(Self {
            inner: crate::servo::Shared::new(crate::interrupt::detach(py, || core::MomentsServo::new(&d, depth, opts))?),
            ctor,
        })
    }

    /// Names of the two out-of-plane invariants (features 4 and 5).
    #[getter]
    fn invariants(&self) -> (&'static str, &'static str) {
        invariant_names(self.inner.lock().desired().invariants)
    }
    /// ``f`` of ``alpha = arg(C_f0)/f`` (2: the principal axis; 3..6 for an n-fold
    /// symmetric target, alpha then defined modulo 2 pi / f).
    #[getter]
    fn alpha_frequency(&self) -> usize {
        self.inner.lock().desired().alpha_frequency
    }

    /// Velocity screw ``(6,)`` for the current contour ``(M, 2)``; ``plane``: the
    /// current object plane ``(A, B, C)`` (1/m), needed by ``current``/``mean``.
    #[pyo3(signature = (current, plane = None))]
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::arg::moment_plane::plane)] plane: Option<(f64, f64, f64)>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let pl = self::plane(plane);
        let inner = &self.inner;
        crate::servo::twist(py, || inner.lock().velocity(&c, pl.as_ref()))
    }

    /// Desired features ``s*`` ``(6,)``.
    #[getter]
    fn desired_features<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.inner.lock().desired().values)
    }
    /// Features ``s`` of the last call ``(6,)`` (NaN before the first call).
    #[getter]
    fn features<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self.inner.lock().current().map_or([f64::NAN; 6], |f| f.values);
        vec_to_py(py, &v)
    }
    /// Error ``s - s*`` of the last call ``(6,)``; the alpha error is in (-pi, pi], its pi
    /// ambiguity resolved with the third-order moment ``C21`` (wrapped to (-pi/2, pi/2]
    /// for a centrally symmetric region).
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.inner.lock().error())
    }
    /// ``L_s*`` ``(6, 6)`` at the goal.
    #[getter]
    fn desired_interaction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(py, &self.inner.lock().desired().interaction)
    }
}
