//! Bindings: the straight-line (decoupled) servo.

use fsvs_core::laws::{self as core, RotationSource, ServoOptions, StraightLineOptions};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{depths, matrix_to_py, points, vec_to_py};
use crate::errors::{LawError, MapPyErr};
use crate::servo::law_pymethods;

/// Straight Cartesian paths by decoupling rotation and translation (paper §3.2).
///
/// Each call estimates ``R = dRc`` from the contours, commands ``w = -rotation_gain *
/// theta_u(R)`` and the translation from IBVS on the de-rotated contour (``"fourier"``,
/// the paper's Fourier-Taylor estimate on the active rotation axes) or from the pose of
/// the plane homography with the desired plane (``"homography"``; with the registration
/// fitted as :func:`contour_pose` does), both expressed in
/// the camera frame so that the camera centre moves on the straight line.
/// ``estimator="auto"``: homography when rx, ry and rz are all actuated, else fourier
/// (the paper's 5-DOF case ``dof=["tx","ty","tz","rx","rz"]``).
///
/// ``correspondence``: how the current contour is aligned with ``desired`` before each
/// step. ``"registration"`` (default): the contour registration, no correspondence
/// needed (``current`` may have any length, start and orientation: an extracted
/// contour); ``"shift"``: the cyclic shift search (``shift_method``, default
/// ``"affine"``; same N); ``"given"``: ``current`` is already in the order of
/// ``desired`` (a simulator's true correspondence, which a camera does not have).
/// ``model``: with the registration, a denser sampling ``(M, 2)`` of the desired outline
/// to register onto (the homography then maps ``desired``): an extracted desired contour
/// resampled to, say, 512 points registers far more accurately than at N = 128.
///
/// Calls on one law from several threads run one at a time; ``copy.deepcopy``
/// copies its state, ``pickle`` rebuilds it from its constructor arguments and
/// current gain (see ``docs/reliability.md``).
#[pyclass(module = "fsvs", name = "StraightLineServo", frozen)]
pub struct StraightLineServo {
    inner: crate::servo::Shared<core::StraightLineServo>,
    ctor: crate::servo::Ctor,
}

law_pymethods! {
    StraightLineServo,
    n_points = "Number of points N.",
    error_rms = "RMS point error of the last call.",
    alignment = "The last shift of the alignment (0 with ``correspondence=\"given\"``).";

    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, rotation_gain = None, dof = None, estimator = String::from("auto"), shift_method = None, frequencies = None, correspondence = None, model = None), text_signature = "(desired, depth, gain=0.5, rotation_gain=None, dof=None, estimator='auto', shift_method=None, frequencies=None, correspondence=None, model=None)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::arg::gain)] gain: f64,
        #[pyo3(from_py_with = crate::convert::arg::opt::rotation_gain)] rotation_gain: Option<f64>,
        dof: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::text::estimator)] estimator: String,
        #[pyo3(from_py_with = crate::convert::arg::text::opt::shift_method)] shift_method: Option<String>,
        frequencies: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::text::opt::correspondence)] correspondence: Option<String>,
        model: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let ctor = crate::servo::ctor!(py; desired, depth, gain, rotation_gain, dof, estimator, shift_method, frequencies, correspondence, model);
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let mask = crate::convert::dof_list(dof)?;
        let source = RotationSource::parse(&estimator, &mask).py_err()?;
        let frequencies = crate::convert::opt_count(frequencies, "frequencies", LawError::new_err)?;
        let sm = crate::convert::correspondence(correspondence.as_deref(), shift_method.as_deref())?;
        let defaults = StraightLineOptions::default();
        let opts = StraightLineOptions {
            servo: ServoOptions {
                gain,
                dof: mask,
                ..defaults.servo
            },
            rotation_gain,
            source,
            correspondence: sm,
            frequencies,
        };
        let mut inner = crate::interrupt::detach(py, || core::StraightLineServo::new(&d, z, opts))?;
        if let Some(m) = model {
            inner
                .set_registration_model(&points(m, "model")?)
                .py_err()?;
        }
        Ok(Self {
            inner: crate::servo::Shared::new(inner),
            ctor,
        })
    }

    /// Velocity screw ``(6,)`` for the current contour ``(M, 2)`` (``M = N`` unless the
    /// correspondence is ``"registration"``).
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let inner = &self.inner;
        crate::servo::twist(py, || inner.lock().velocity(&c))
    }

    /// The last rotation estimate ``dRc`` (3, 3).
    #[getter]
    fn rotation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(py, self.inner.lock().rotation())
    }
    /// theta-u of the last rotation estimate, degrees (3,).
    #[getter]
    fn angles_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let w = fsvs_core::geometry::so3_log(self.inner.lock().rotation()) * 180.0 / std::f64::consts::PI;
        vec_to_py(py, w.as_slice())
    }
    /// The last aligned current contour ``(N, 2)`` (in the order of ``desired``).
    #[getter]
    fn aligned<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::convert::points_to_py(py, self.inner.lock().aligned())
    }
    /// The rotation estimator in use: ``"fourier"`` or ``"homography"``.
    #[getter]
    fn estimator(&self) -> &'static str {
        match self.inner.lock().source() {
            RotationSource::Fourier => "fourier",
            RotationSource::Homography => "homography",
        }
    }
    /// Rotation gain (1/s).
    #[getter]
    fn get_rotation_gain(&self) -> f64 {
        self.inner.lock().rotation_gain()
    }
    #[setter]
    fn set_rotation_gain(&self, g: f64) -> PyResult<()> {
        self.inner.lock().set_rotation_gain(g).py_err()
    }
}
