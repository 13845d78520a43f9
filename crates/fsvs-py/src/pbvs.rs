//! Bindings: position-based visual servoing.

use fsvs_core::laws::{self as core, PbvsOptions, ServoOptions};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

use crate::convert::{matrix4, matrix_to_py, points};
use crate::errors::MapPyErr;
use crate::servo::law_pymethods;

/// ``plane``: ``None`` or ``(normal (3,), distance)``; a wrong type (a bool among the
/// numbers included) is a `TypeError` naming ``plane``.
fn pbvs_plane(obj: &Bound<'_, PyAny>) -> PyResult<Option<([f64; 3], f64)>> {
    if obj.is_none() {
        return Ok(None);
    }
    let items: Vec<Bound<'_, PyAny>> = match (obj.cast::<PyTuple>(), obj.cast::<PyList>()) {
        (Ok(t), _) => t.iter().collect(),
        (_, Ok(l)) => l.iter().collect(),
        _ => {
            return Err(crate::convert::type_error(
                "plane",
                "a (normal, distance) pair",
                obj,
            ))
        }
    };
    let [n, d] = items.as_slice() else {
        return Err(crate::convert::type_error(
            "plane",
            "a (normal, distance) pair",
            obj,
        ));
    };
    let normal = crate::convert::vector::<3>(n, "plane normal")?;
    Ok(Some((normal, crate::convert::named_number(d, "plane")?)))
}

/// Position-based servoing on ``e = (c*t_c, thetau(c*R_c))``: ``v = -gain * R^T t``,
/// ``w = -gain * thetau`` with ``(R, t)`` the current camera pose in the desired
/// camera frame (``cdMc``): the camera centre moves on the straight line to the goal.
///
/// ``plane``: ``(normal (3,), distance)`` of the object plane in the desired camera
/// frame (metres), needed by :meth:`velocity_from_points` (pose from the homography
/// of corresponded points) and :meth:`velocity_from_contour`. ``desired``: the desired
/// contour ``(N, 2)`` for :meth:`velocity_from_contour` (the pose from the contour
/// registration, no correspondence; ``correspondence`` as for
/// :class:`StraightLineServo`). ``dof``: actuated axes (others get 0).
///
/// Calls on one law from several threads run one at a time; ``copy.deepcopy``
/// copies its state, ``pickle`` rebuilds it from its constructor arguments and
/// current gain (see ``docs/reliability.md``).
#[pyclass(module = "fsvs", name = "PBVS", frozen)]
pub struct Pbvs {
    inner: crate::servo::Shared<core::Pbvs>,
    ctor: crate::servo::Ctor,
}

law_pymethods! {
    Pbvs;

    #[new]
    #[pyo3(signature = (gain = 0.5, dof = None, plane = None, desired = None, correspondence = None))]
    fn new(
        py: Python<'_>,
        #[pyo3(from_py_with = crate::convert::arg::gain)] gain: f64,
        dof: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = pbvs_plane)] plane: Option<([f64; 3], f64)>,
        desired: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::text::opt::correspondence)] correspondence: Option<String>,
    ) -> PyResult<Self> {
        let ctor = crate::servo::ctor!(py; gain, dof, plane, desired, correspondence);
        let mask = crate::convert::dof_list(dof)?;
        let pl = plane.map(|(n, d)| (Vector3::new(n[0], n[1], n[2]), d));
        let mut inner = core::Pbvs::new(PbvsOptions {
            servo: ServoOptions {
                gain,
                dof: mask,
                ..ServoOptions::default()
            },
            plane: pl,
        })
        .py_err()?;
        let mode = crate::convert::correspondence(correspondence.as_deref(), None)?;
        if let Some(d) = desired {
            inner
                .set_desired_contour(&points(d, "desired")?, mode)
                .py_err()?;
        }
        Ok(Self {
            inner: crate::servo::Shared::new(inner),
            ctor,
        })
    }

    /// Velocity screw ``(6,)`` for the camera pose ``cdMc`` ``(4, 4)`` (desired frame).
    #[allow(non_snake_case)]
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        cdMc: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = matrix4(cdMc, "cdMc")?;
        let inner = &self.inner;
        crate::servo::twist(py, || inner.lock().velocity(&m))
    }

    /// Velocity screw ``(6,)`` with the pose from the homography between the
    /// corresponded ``current`` and ``desired`` points ``(N, 2)`` (normalized, N >= 4).
    fn velocity_from_points<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        desired: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let d = points(desired, "desired")?;
        let inner = &self.inner;
        crate::servo::twist(py, || inner.lock().velocity_from_points(&c, &d))
    }

    /// Velocity screw ``(6,)`` with the pose from the current contour ``(M, 2)`` alone:
    /// registered onto ``desired`` (no correspondence) and fitted with ``plane`` as
    /// :func:`contour_pose` does.
    fn velocity_from_contour<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let inner = &self.inner;
        crate::servo::twist(py, || inner.lock().velocity_from_contour(&c))
    }

    /// The last shift of the contour alignment (0 before :meth:`velocity_from_contour`).
    #[getter]
    fn shift(&self) -> usize {
        self.inner.lock().shift()
    }

    /// The pose ``cdMc`` ``(4, 4)`` used by the last call.
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(py, self.inner.lock().pose())
    }
}
