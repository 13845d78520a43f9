//! Python exceptions and the mapping of every core error kind onto them.
//!
//! All exceptions derive from `FsvsError`, itself a `ValueError`, so callers
//! can catch `ValueError` generally or a specific kind.

use fsvs_core::camera::CameraError as CoreCameraError;
use fsvs_core::contour::ContourError as CoreContourError;
use fsvs_core::geometry::GeometryError as CoreGeometryError;
use fsvs_core::interaction::InteractionError as CoreInteractionError;
use fsvs_core::laws::{LawError as CoreLawError, PathError as CorePathError};
use fsvs_core::moments::MomentError as CoreMomentError;
use fsvs_core::registration::RegistrationError as CoreRegistrationError;
use fsvs_core::rotation::RotationError as CoreRotationError;
use fsvs_core::shift::ShiftError as CoreShiftError;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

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

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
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
    Ok(())
}

/// Conversion of a core error into the matching Python exception.
pub trait ToPyErr {
    /// The Python exception.
    fn to_py(&self) -> PyErr;
}

impl ToPyErr for CoreContourError {
    fn to_py(&self) -> PyErr {
        ContourError::new_err(self.to_string())
    }
}

impl ToPyErr for CoreCameraError {
    fn to_py(&self) -> PyErr {
        CameraError::new_err(self.to_string())
    }
}

impl ToPyErr for CoreGeometryError {
    fn to_py(&self) -> PyErr {
        GeometryError::new_err(self.to_string())
    }
}

impl ToPyErr for CoreMomentError {
    fn to_py(&self) -> PyErr {
        MomentError::new_err(self.to_string())
    }
}

impl ToPyErr for CoreShiftError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreShiftError::Contour(e) => e.to_py(),
            other => ShiftError::new_err(other.to_string()),
        }
    }
}

impl ToPyErr for CoreInteractionError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreInteractionError::Contour(e) => e.to_py(),
            other => InteractionError::new_err(other.to_string()),
        }
    }
}

impl ToPyErr for CoreRotationError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreRotationError::Contour(e) => e.to_py(),
            CoreRotationError::Geometry(e) => e.to_py(),
            other => RotationError::new_err(other.to_string()),
        }
    }
}

impl ToPyErr for CoreLawError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreLawError::Contour(e) => e.to_py(),
            CoreLawError::Interaction(e) => e.to_py(),
            CoreLawError::Shift(e) => e.to_py(),
            CoreLawError::Rotation(e) => e.to_py(),
            CoreLawError::Geometry(e) => e.to_py(),
            CoreLawError::Moment(e) => e.to_py(),
            other => LawError::new_err(other.to_string()),
        }
    }
}

impl ToPyErr for CorePathError {
    fn to_py(&self) -> PyErr {
        match self {
            CorePathError::Law(e) => e.to_py(),
            CorePathError::Geometry(e) => e.to_py(),
            other => PathError::new_err(other.to_string()),
        }
    }
}

impl ToPyErr for CoreRegistrationError {
    fn to_py(&self) -> PyErr {
        match self {
            CoreRegistrationError::Contour(e) => e.to_py(),
            CoreRegistrationError::Shift(e) => e.to_py(),
            CoreRegistrationError::Geometry(e) => e.to_py(),
            other => RegistrationError::new_err(other.to_string()),
        }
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
