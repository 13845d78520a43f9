//! Python exceptions and the mapping of every core error kind onto them.
//!
//! All exceptions derive from `FsvsError`, itself a `ValueError`, so callers
//! can catch `ValueError` generally or a specific kind. Every exception has an
//! attribute `parameter`: the name of the argument (or option, field) the error
//! is about, as the core knows it (`error.parameter()` on the core's error
//! enums), or `None` (the class attribute) when the error names none.

use fsvs_core::camera::CameraError as CoreCameraError;
use fsvs_core::contour::ContourError as CoreContourError;
use fsvs_core::geometry::GeometryError as CoreGeometryError;
use fsvs_core::image::ImageError as CoreImageError;
use fsvs_core::interaction::InteractionError as CoreInteractionError;
use fsvs_core::interrupt::Interrupted as CoreInterrupted;
use fsvs_core::laws::{LawError as CoreLawError, PathError as CorePathError};
use fsvs_core::memory::AllocError as CoreAllocError;
use fsvs_core::moments::MomentError as CoreMomentError;
use fsvs_core::registration::RegistrationError as CoreRegistrationError;
use fsvs_core::rotation::RotationError as CoreRotationError;
use fsvs_core::shift::ShiftError as CoreShiftError;
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyValueError};
use pyo3::prelude::*;
use pyo3::PyTypeInfo;

create_exception!(
    fsvs,
    FsvsError,
    PyValueError,
    "Base class of every error raised by the fsvs core."
);
create_exception!(
    fsvs,
    ContourError,
    FsvsError,
    "Invalid contour: shape, non-finite values, too few points, zero area."
);
create_exception!(fsvs, CameraError, FsvsError, "Invalid camera intrinsics.");
create_exception!(
    fsvs,
    ShiftError,
    FsvsError,
    "Invalid input to the cyclic shift search."
);
create_exception!(
    fsvs,
    InteractionError,
    FsvsError,
    "Invalid depths, DOF mask or interaction matrix input."
);
create_exception!(
    fsvs,
    LawError,
    FsvsError,
    "Invalid control-law parameter (gain, weights, frequencies, ...)."
);
create_exception!(
    fsvs,
    RotationError,
    FsvsError,
    "Invalid input to the rotation estimation."
);
create_exception!(
    fsvs,
    GeometryError,
    FsvsError,
    "Invalid pose, rotation or homography."
);
create_exception!(
    fsvs,
    MomentError,
    FsvsError,
    "Invalid input to the image moments: degenerate region, bad depth or area."
);
create_exception!(
    fsvs,
    PathError,
    FsvsError,
    "Invalid waypoints, tolerances or weight bounds."
);

create_exception!(
    fsvs,
    RegistrationError,
    FsvsError,
    "Invalid input to the contour registration, or no homography between the contours."
);

create_exception!(
    fsvs,
    ImageError,
    FsvsError,
    "Base class of the imaging errors: a bad image, image option or camera file."
);
create_exception!(
    fsvs,
    NoContourError,
    ImageError,
    "The image holds no usable target contour (no contrast, or only tiny blobs)."
);
create_exception!(
    fsvs,
    AmbiguousContourError,
    ImageError,
    "Several closed contours of (nearly) the same area: which one is the target?"
);
create_exception!(
    fsvs,
    BorderContactError,
    ImageError,
    "The target contour touches the image border: it is cut, not closed."
);
create_exception!(
    fsvs,
    RenderError,
    ImageError,
    "The target cannot be rendered (a point behind the camera, bad parameters)."
);

/// `err` with its `parameter` attribute set (left to the class's `None` when
/// `parameter` is `None`).
pub fn with_parameter(err: PyErr, parameter: Option<&str>) -> PyErr {
    if let Some(name) = parameter {
        Python::attach(|py| {
            // an exception instance takes attributes; a failure leaves the class's None
            let _ = err.value(py).setattr("parameter", name);
        });
    }
    err
}

/// The exception `T` with the message `msg` and the attribute `parameter`.
pub fn raise<T: PyTypeInfo>(msg: String, parameter: Option<&str>) -> PyErr {
    with_parameter(PyErr::new::<T, _>(msg), parameter)
}

/// `result` with the attribute `parameter = name` on its error.
pub fn tag<T>(name: &str, result: PyResult<T>) -> PyResult<T> {
    result.map_err(|e| with_parameter(e, Some(name)))
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // the default of every subclass: the error names no parameter
    py.get_type::<FsvsError>().setattr("parameter", py.None())?;
    m.add("FsvsError", py.get_type::<FsvsError>())?;
    m.add("ContourError", py.get_type::<ContourError>())?;
    m.add("CameraError", py.get_type::<CameraError>())?;
    m.add("ShiftError", py.get_type::<ShiftError>())?;
    m.add("InteractionError", py.get_type::<InteractionError>())?;
    m.add("LawError", py.get_type::<LawError>())?;
    m.add("RotationError", py.get_type::<RotationError>())?;
    m.add("GeometryError", py.get_type::<GeometryError>())?;
    m.add("PathError", py.get_type::<PathError>())?;
    m.add("MomentError", py.get_type::<MomentError>())?;
    m.add("RegistrationError", py.get_type::<RegistrationError>())?;
    m.add("ImageError", py.get_type::<ImageError>())?;
    m.add("NoContourError", py.get_type::<NoContourError>())?;
    m.add(
        "AmbiguousContourError",
        py.get_type::<AmbiguousContourError>(),
    )?;
    m.add("BorderContactError", py.get_type::<BorderContactError>())?;
    m.add("RenderError", py.get_type::<RenderError>())?;
    Ok(())
}

/// Conversion of a core error into the matching Python exception.
pub trait ToPyErr {
    /// The Python exception.
    fn to_py(&self) -> PyErr;
}

impl ToPyErr for CoreContourError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreContourError::Memory(e) => e.to_py(),
            other => raise::<ContourError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CoreCameraError {
    fn to_py(&self) -> PyErr {
        raise::<CameraError>(self.to_string(), self.parameter())
    }
}

impl ToPyErr for CoreGeometryError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreGeometryError::Memory(e) => e.to_py(),
            other => raise::<GeometryError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CoreMomentError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreMomentError::Memory(e) => e.to_py(),
            other => raise::<MomentError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CoreShiftError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreShiftError::Memory(e) => e.to_py(),
            CoreShiftError::Contour(e) => e.to_py(),
            other => raise::<ShiftError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CoreInteractionError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreInteractionError::Memory(e) => e.to_py(),
            CoreInteractionError::Contour(e) => e.to_py(),
            other => raise::<InteractionError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CoreRotationError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreRotationError::Memory(e) => e.to_py(),
            CoreRotationError::Interrupted(e) => e.to_py(),
            CoreRotationError::Contour(e) => e.to_py(),
            CoreRotationError::Geometry(e) => e.to_py(),
            other => raise::<RotationError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CoreLawError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreLawError::Memory(e) => e.to_py(),
            CoreLawError::Interrupted(e) => e.to_py(),
            CoreLawError::Contour(e) => e.to_py(),
            CoreLawError::Interaction(e) => e.to_py(),
            CoreLawError::Shift(e) => e.to_py(),
            CoreLawError::Rotation(e) => e.to_py(),
            CoreLawError::Geometry(e) => e.to_py(),
            CoreLawError::Moment(e) => e.to_py(),
            CoreLawError::Registration(e) => e.to_py(),
            other => raise::<LawError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CorePathError {
    fn to_py(&self) -> PyErr {
        match self {
            CorePathError::Memory(e) => e.to_py(),
            CorePathError::Law(e) => e.to_py(),
            CorePathError::Geometry(e) => e.to_py(),
            other => raise::<PathError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CoreRegistrationError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreRegistrationError::Memory(e) => e.to_py(),
            CoreRegistrationError::Interrupted(e) => e.to_py(),
            CoreRegistrationError::Contour(e) => e.to_py(),
            CoreRegistrationError::Shift(e) => e.to_py(),
            CoreRegistrationError::Geometry(e) => e.to_py(),
            other => raise::<RegistrationError>(other.to_string(), other.parameter()),
        }
    }
}

impl ToPyErr for CoreImageError {
    fn to_py(&self) -> PyErr {
        let (msg, parameter) = (self.to_string(), self.parameter());
        match self {
            CoreImageError::Memory(e) => e.to_py(),
            CoreImageError::Interrupted(e) => e.to_py(),
            CoreImageError::Invalid { .. } => raise::<ImageError>(msg, parameter),
            CoreImageError::NoContour(_) => raise::<NoContourError>(msg, parameter),
            CoreImageError::Ambiguous(_) => raise::<AmbiguousContourError>(msg, parameter),
            CoreImageError::BorderContact(_) => raise::<BorderContactError>(msg, parameter),
            CoreImageError::Render { .. } => raise::<RenderError>(msg, parameter),
        }
    }
}

/// A refused allocation is Python's `MemoryError` (not an `FsvsError`: the input is
/// valid, the machine is short of memory), with `parameter` naming the argument whose
/// size it is and a message with the bytes asked for.
impl ToPyErr for CoreAllocError {
    fn to_py(&self) -> PyErr {
        raise::<PyMemoryError>(self.to_string(), self.parameter())
    }
}

/// An interrupted core call raises what the signal handler raised (normally
/// `KeyboardInterrupt`; see `crate::interrupt`).
impl ToPyErr for CoreInterrupted {
    fn to_py(&self) -> PyErr {
        crate::interrupt::take().unwrap_or_else(|| PyKeyboardInterrupt::new_err(()))
    }
}

/// `result.map_err(|e| e.to_py())` as a method.
pub trait MapPyErr<T> {
    /// Maps the error to its Python exception.
    fn py_err(self) -> PyResult<T>;
}

impl<T, E: ToPyErr> MapPyErr<T> for Result<T, E> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(|e| e.to_py())
    }
}
