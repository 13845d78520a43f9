//! Bindings: registration and pose of a contour without correspondences,
//! homography decomposition and the target plane.

use fsvs_core::geometry as geo;
use fsvs_core::registration::{self as core, RegistrationOptions};
use nalgebra::{Matrix3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{matrix3, matrix4, matrix_to_py, opt_count, points, vec_to_py, vector};
use crate::errors::{MapPyErr, RegistrationError};

/// Result of :func:`register_contours`.
///
/// ``homography`` (3, 3): ``[x_c, y_c, 1] ~ H [x_d, y_d, 1]`` (unit Frobenius norm,
/// ``H[2, 2] >= 0``, the convention of :func:`estimate_homography`). ``shift``: the
/// index of the current point nearest to the image of ``desired[0]`` (for contours of
/// equal length listed the same way round, the cyclic shift of :func:`estimate_shift`);
/// ``offset``: that position along the current contour in samples (sub-sample).
/// ``rms``: RMS distance of the mapped desired points to the current contour (the cubic
/// through its samples; normalized image units). ``iterations``: Gauss-Newton iterations of the chosen
/// candidate; ``candidates``: candidates refined; ``ties``: candidates that ended equally
/// good (a symmetric shape: the smallest rotation was taken); ``rotation_deg``: the
/// in-plane rotation implied by ``H``; ``reversed``: the current contour runs the other
/// way round; ``tracked``: the candidate refined from the ``prior`` homography of
/// :meth:`ContourRegistration.register` was kept.
#[pyclass(module = "fsvs", name = "Registration", frozen, eq)]
#[derive(PartialEq)]
pub struct Registration {
    /// Sample index of the image of desired[0].
    #[pyo3(get)]
    pub shift: usize,
    /// Its sub-sample position.
    #[pyo3(get)]
    pub offset: f64,
    /// RMS point-to-curve distance.
    #[pyo3(get)]
    pub rms: f64,
    /// Gauss-Newton iterations.
    #[pyo3(get)]
    pub iterations: usize,
    /// Tied candidates.
    #[pyo3(get)]
    pub ties: usize,
    /// Candidates refined.
    #[pyo3(get)]
    pub candidates: usize,
    /// Implied in-plane rotation, degrees.
    #[pyo3(get)]
    pub rotation_deg: f64,
    /// Whether current runs the other way round.
    #[pyo3(get)]
    pub reversed: bool,
    /// Whether the prior's candidate was kept.
    #[pyo3(get)]
    pub tracked: bool,
    h: [[f64; 3]; 3],
}

#[pymethods]
impl Registration {
    /// All the fields as a dict ``{name: value}`` (arrays as numpy arrays).
    fn get_all<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        crate::convert::fields_dict(
            slf.as_any(),
            &[
                "shift",
                "offset",
                "rms",
                "iterations",
                "ties",
                "candidates",
                "rotation_deg",
                "reversed",
                "tracked",
                "homography",
            ],
        )
    }

    /// The homography ``(3, 3)``.
    #[getter]
    fn homography<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(py, &Matrix3::from_fn(|i, j| self.h[i][j]))
    }

    /// Rebuilds a registration from its fields (for pickling).
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn _rebuild(
        shift: usize,
        offset: f64,
        rms: f64,
        iterations: usize,
        ties: usize,
        candidates: usize,
        rotation_deg: f64,
        reversed: bool,
        tracked: bool,
        h: [[f64; 3]; 3],
    ) -> Self {
        Self {
            shift,
            offset,
            rms,
            iterations,
            ties,
            candidates,
            rotation_deg,
            reversed,
            tracked,
            h,
        }
    }

    /// Pickles by the fields (exact round trip).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let r = slf.get();
        let py = slf.py();
        let fields = (
            r.shift,
            r.offset,
            r.rms,
            r.iterations,
            r.ties,
            r.candidates,
            r.rotation_deg,
            r.reversed,
            r.tracked,
            r.h,
        );
        Ok((slf.get_type().getattr("_rebuild")?, fields)
            .into_pyobject(py)?
            .into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "Registration(shift={}, offset={:.4}, rms={:.3e}, iterations={}, ties={}, \
             candidates={}, rotation_deg={:.3}, reversed={})",
            self.shift,
            self.offset,
            self.rms,
            self.iterations,
            self.ties,
            self.candidates,
            self.rotation_deg,
            if self.reversed { "True" } else { "False" }
        )
    }
}

impl Registration {
    fn from_core(r: &core::Registration) -> Self {
        let m = r.homography;
        Self {
            shift: r.shift,
            offset: r.offset,
            rms: r.rms,
            iterations: r.iterations,
            ties: r.ties,
            candidates: r.candidates,
            rotation_deg: r.rotation.to_degrees(),
            reversed: r.reversed,
            tracked: r.tracked,
            h: [
                [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
                [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
            ],
        }
    }
}

/// The options from the keyword arguments (counts checked as integers here, ranges in
/// the core).
fn options(
    candidates: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    tolerance: f64,
    tie_tolerance: Option<f64>,
) -> PyResult<RegistrationOptions> {
    let defaults = RegistrationOptions::default();
    let err = RegistrationError::new_err;
    Ok(RegistrationOptions {
        candidates: opt_count(candidates, "candidates", err)?.unwrap_or(defaults.candidates),
        max_iterations: opt_count(max_iterations, "max_iterations", err)?
            .unwrap_or(defaults.max_iterations),
        tolerance,
        tie_tolerance: tie_tolerance.unwrap_or(defaults.tie_tolerance),
    })
}

/// The plane ``(nx, ny, nz, d)`` from a Python sequence of 4 numbers: the unit normal
/// and the distance ``d > 0`` (metres) with ``n . P = d`` in the desired camera frame.
fn plane(obj: &Bound<'_, PyAny>) -> PyResult<(Vector3<f64>, f64)> {
    let p = vector::<4>(obj, "desired_plane")?;
    Ok((Vector3::new(p[0], p[1], p[2]), p[3]))
}

/// A reusable registration against one ``desired`` contour ``(N, 2)`` (normalized
/// coordinates, N >= 8): the desired contour's spectra and normalization are prepared
/// once, and each :meth:`register` call allocates nothing (for current contours no
/// longer than those seen). See :func:`register_contours` for the method and options.
///
/// ``pickle`` and ``copy.deepcopy`` rebuild it from its desired contour and options
/// (a registration keeps no state between calls but its workspace).
#[pyclass(module = "fsvs", name = "ContourRegistration", frozen)]
pub struct ContourRegistration {
    inner: crate::servo::Shared<core::ContourRegistration>,
    ctor: crate::servo::Ctor,
}

#[pymethods]
impl ContourRegistration {
    #[new]
    #[pyo3(signature = (desired, *, candidates = None, max_iterations = None, tolerance = 1e-6, tie_tolerance = None))]
    fn new(
        py: Python<'_>,
        desired: &Bound<'_, PyAny>,
        candidates: Option<&Bound<'_, PyAny>>,
        max_iterations: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::tolerance)] tolerance: f64,
        #[pyo3(from_py_with = crate::convert::arg::opt::tie_tolerance)] tie_tolerance: Option<f64>,
    ) -> PyResult<Self> {
        let d = points(desired, "desired")?;
        let opts = options(candidates, max_iterations, tolerance, tie_tolerance)?;
        let inner = crate::interrupt::detach(py, || core::ContourRegistration::new(&d, opts))?;
        let ctor =
            crate::servo::ctor!(py; desired, candidates, max_iterations, tolerance, tie_tolerance);
        Ok(Self {
            inner: crate::servo::Shared::new(inner),
            ctor,
        })
    }

    /// Pickling (and ``copy``) rebuilds the registration from its desired contour and
    /// options: ``(copyreg.__newobj_ex__, (ContourRegistration, (), kwargs))``.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.get().ctor.reduce(slf.as_any(), 0.0, None)
    }

    /// Registers ``current`` ``(M, 2)`` (any length >= 8, any start, either orientation).
    ///
    /// ``prior``: a homography ``(3, 3)`` near the answer (the last frame's, in a loop):
    /// the candidate refined from it is kept when its mean squared residual is within
    /// ``1 + PRIOR_BAND`` (10x) of the best one's and it does not fold the contour, so that
    /// a symmetric shape keeps its twin from frame to frame (``Registration.tracked``).
    #[pyo3(signature = (current, prior = None))]
    fn register(
        &self,
        py: Python<'_>,
        current: &Bound<'_, PyAny>,
        prior: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Registration> {
        let c = points(current, "current")?;
        let prior = prior.map(|p| matrix3(p, "prior")).transpose()?;
        let inner = &self.inner;
        let r = crate::interrupt::detach(py, || inner.lock().register_near(&c, prior.as_ref()))?;
        Ok(Registration::from_core(&r))
    }

    /// The pose ``cdMc`` ``(4, 4)`` of the current camera in the desired camera frame from
    /// ``current``, with the target plane ``desired_plane = (nx, ny, nz, d)`` known in the
    /// desired camera frame (see :func:`contour_pose`).
    fn pose<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        desired_plane: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = points(current, "current")?;
        let (n, d) = plane(desired_plane)?;
        let inner = &self.inner;
        let (m, _) =
            crate::interrupt::detach(py, || core::contour_pose(&mut inner.lock(), &c, &n, d))?;
        matrix_to_py(py, &m)
    }

    /// Number of points of the desired contour.
    #[getter]
    fn n_points(&self) -> usize {
        self.inner.lock().len()
    }
}

/// The plane homography between two closed contours without point correspondences.
///
/// ``current`` ``(M, 2)`` and ``desired`` ``(N, 2)``: normalized image coordinates, any
/// lengths >= 8, any starting points, either orientation; they may be projections of the
/// same target points (then the result is exact) or independent arc-length samplings of
/// the outline (contours extracted from two images). Returns a :class:`Registration`
/// with ``current ~ H desired``.
///
/// Method (``docs/conventions.md``): the ``candidates`` best local optima of the affine
/// shift score (plus its tied twins), a normalized DLT at each, then Gauss-Newton on the
/// point-to-curve distance over the 8 homography parameters (at most ``max_iterations``,
/// stopping when an iteration gains less than ``tolerance`` of the residual); the lowest
/// residual wins, and candidates within ``tie_tolerance`` (default 0.05) of it tie, the
/// smallest rotation taken.
#[pyfunction]
#[pyo3(signature = (current, desired, *, candidates = None, max_iterations = None, tolerance = 1e-6, tie_tolerance = None))]
pub fn register_contours(
    py: Python<'_>,
    current: &Bound<'_, PyAny>,
    desired: &Bound<'_, PyAny>,
    candidates: Option<&Bound<'_, PyAny>>,
    max_iterations: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = crate::convert::arg::tolerance)] tolerance: f64,
    #[pyo3(from_py_with = crate::convert::arg::opt::tie_tolerance)] tie_tolerance: Option<f64>,
) -> PyResult<Registration> {
    let c = points(current, "current")?;
    let d = points(desired, "desired")?;
    let opts = options(candidates, max_iterations, tolerance, tie_tolerance)?;
    let r = crate::interrupt::detach(py, || core::register_contours(&c, &d, opts))?;
    Ok(Registration::from_core(&r))
}

/// The pose ``cdMc`` ``(4, 4)`` of the current camera in the desired camera frame from
/// two contours, without correspondences: :func:`register_contours`, the homography
/// decomposed (:func:`decompose_homography`) with the target plane
/// ``desired_plane = (nx, ny, nz, d)`` known in the desired camera frame (``n . P = d``,
/// unit normal, ``d > 0`` metres; see :func:`target_plane`), then the 6 pose parameters
/// fitted to the registration's point-to-curve residual with that plane (more accurate
/// than the decomposition from extracted contours; ``docs/conventions.md``). The
/// options are those of :func:`register_contours`.
#[pyfunction]
#[pyo3(signature = (current, desired, desired_plane, *, candidates = None, max_iterations = None, tolerance = 1e-6, tie_tolerance = None))]
#[allow(clippy::too_many_arguments)]
pub fn contour_pose<'py>(
    py: Python<'py>,
    current: &Bound<'py, PyAny>,
    desired: &Bound<'py, PyAny>,
    desired_plane: &Bound<'py, PyAny>,
    candidates: Option<&Bound<'py, PyAny>>,
    max_iterations: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = crate::convert::arg::tolerance)] tolerance: f64,
    #[pyo3(from_py_with = crate::convert::arg::opt::tie_tolerance)] tie_tolerance: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let c = points(current, "current")?;
    let d = points(desired, "desired")?;
    let (n, dist) = plane(desired_plane)?;
    let opts = options(candidates, max_iterations, tolerance, tie_tolerance)?;
    let (m, _) = crate::interrupt::detach(py, || {
        let mut reg = core::ContourRegistration::new(&d, opts)?;
        core::contour_pose(&mut reg, &c, &n, dist)
    })?;
    matrix_to_py(py, &m)
}

/// `(cRd, ctd)` as numpy arrays.
type RotationAndTranslation<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// Decomposes a plane homography ``H`` (3, 3) (``current ~ H desired``) with the plane
/// ``normal . P_d = distance`` known in the desired camera frame: returns ``(cRd, ctd)``,
/// the rotation ``(3, 3)`` and translation ``(3,)`` (metres) of the desired camera frame
/// in the current one (``H ~ cRd + ctd n^T / d``).
#[pyfunction]
pub fn decompose_homography<'py>(
    py: Python<'py>,
    homography: &Bound<'py, PyAny>,
    normal: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::distance)] distance: f64,
) -> PyResult<RotationAndTranslation<'py>> {
    let h = matrix3(homography, "homography")?;
    let n = Vector3::from(vector::<3>(normal, "normal")?);
    let (r, t) = geo::decompose_homography(&h, &n, distance).py_err()?;
    Ok((matrix_to_py(py, &r)?, vec_to_py(py, t.as_slice())))
}

/// The target plane ``(nx, ny, nz, d)`` ``(4,)`` in a camera frame from the target pose
/// ``cMo`` (4, 4) (the target lies in its plane z = 0): ``n . P = d`` with ``d > 0``, the
/// camera centre's distance to the plane. Pass it as ``desired_plane`` with the desired
/// pose to :func:`contour_pose`.
#[pyfunction]
#[allow(non_snake_case)]
pub fn target_plane<'py>(
    py: Python<'py>,
    cMo: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = matrix4(cMo, "cMo")?;
    let (n, d) = core::target_plane(&m).py_err()?;
    Ok(vec_to_py(py, &[n.x, n.y, n.z, d]))
}
