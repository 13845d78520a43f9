//! Conversions between Python objects and core types, with shape checks.
//!
//! Inputs are anything `numpy.asarray` understands, cast to float64. Points
//! are `(N, 2)` (or `(N, 1, 2)` as OpenCV returns); depths a scalar or `(N,)`;
//! rotations `(3, 3)`; poses `(4, 4)`.

use fsvs_core::interaction::{Depths, DofMask};
use fsvs_core::Point2;
use nalgebra::{Matrix3, Matrix4};
use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat};

use crate::errors::{ContourError, GeometryError, InteractionError, LawError, MapPyErr};

type Maker = fn(String) -> PyErr;

fn contour_err(msg: String) -> PyErr {
    ContourError::new_err(msg)
}
fn geometry_err(msg: String) -> PyErr {
    GeometryError::new_err(msg)
}
fn interaction_err(msg: String) -> PyErr {
    InteractionError::new_err(msg)
}
fn law_err(msg: String) -> PyErr {
    LawError::new_err(msg)
}

/// A float64 array view of `obj` with its shape and data (row-major copy).
fn as_f64(
    obj: &Bound<'_, PyAny>,
    name: &'static str,
    expected: &str,
    err: Maker,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let arr = obj
        .extract::<PyArrayLikeDyn<'_, f64, AllowTypeChange>>()
        .map_err(|e| {
            err(format!(
            "{name}: expected an array of numbers of shape {expected}, could not convert it ({e})"
        ))
        })?;
    let shape = arr.shape().to_vec();
    // A C-contiguous array (the usual case) is one memcpy; others are walked in
    // logical (row-major) order (`as_slice` also accepts Fortran order, hence the
    // explicit C-order test). The copy is allocated fallibly: MemoryError naming `name`.
    let mut data = buffer::<f64>(arr.len(), name)?;
    match arr.as_slice() {
        Ok(s) if arr.is_c_contiguous() => data.extend_from_slice(s),
        _ => data.extend(arr.as_array().iter().copied()),
    }
    Ok((shape, data))
}

/// An empty vector with room for `n` elements, or Python's `MemoryError` naming
/// `name` (the argument whose size it is) when the allocator refuses.
pub fn buffer<T>(n: usize, name: &'static str) -> PyResult<Vec<T>> {
    fsvs_core::memory::try_with_capacity(n, name).py_err()
}

fn fmt_shape(shape: &[usize]) -> String {
    let inner: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
    if inner.len() == 1 {
        format!("({},)", inner[0])
    } else {
        format!("({})", inner.join(", "))
    }
}

/// Points `(N, 2)` or `(N, 1, 2)` → `Vec<[x, y]>` (values unchecked: the core validates).
pub fn points(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Vec<Point2>> {
    crate::errors::tag(
        name,
        (|| -> PyResult<Vec<Point2>> {
            let arr = obj
                .extract::<PyArrayLikeDyn<'_, f64, AllowTypeChange>>()
                .map_err(|e| {
                    contour_err(format!(
                "{name}: expected an array of numbers of shape (N, 2), could not convert it ({e})"
            ))
                })?;
            let shape = arr.shape();
            if !matches!(shape, [_, 2] | [_, 1, 2]) {
                return Err(ContourError::new_err(format!(
                    "{name}: expected shape (N, 2) or (N, 1, 2), got {}",
                    fmt_shape(shape)
                )));
            }
            // Called on every control step: copy straight into the points (one fallible
            // allocation, no intermediate buffer); a C-contiguous array (as numpy arrays
            // usually are) is read as a slice (`as_slice` also accepts Fortran order,
            // hence the explicit test), others in logical (row-major) order.
            let mut out = buffer::<Point2>(shape[0], name)?;
            match arr.as_slice() {
                Ok(s) if arr.is_c_contiguous() => {
                    out.extend(s.chunks_exact(2).map(|c| [c[0], c[1]]))
                }
                _ => {
                    let mut values = arr.as_array().into_iter().copied();
                    while let (Some(x), Some(y)) = (values.next(), values.next()) {
                        out.push([x, y]);
                    }
                }
            }
            Ok(out)
        })(),
    )
}

/// 3D points `(N, 3)`, or planar `(N, 2)` (z = 0).
pub fn points3(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Vec<[f64; 3]>> {
    crate::errors::tag(
        name,
        (|| -> PyResult<Vec<[f64; 3]>> {
            let (shape, data) = as_f64(obj, name, "(N, 3)", geometry_err)?;
            match shape.as_slice() {
                [n, 3] => {
                    let mut out = buffer(*n, name)?;
                    out.extend(data.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
                    Ok(out)
                }
                [n, 2] => {
                    let mut out = buffer(*n, name)?;
                    out.extend(data.chunks_exact(2).map(|c| [c[0], c[1], 0.0]));
                    Ok(out)
                }
                _ => Err(GeometryError::new_err(format!(
            "{name}: expected shape (N, 3) (or (N, 2) for points on the plane z = 0), got {}",
            fmt_shape(&shape)
        ))),
            }
        })(),
    )
}

/// A scalar or `(N,)` depth (metres; the core checks the values and the length).
pub fn depths(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Depths> {
    crate::errors::tag(
        name,
        (|| -> PyResult<Depths> {
            if obj.is_instance_of::<PyBool>() {
                return Err(InteractionError::new_err(format!(
                    "{name}: expected a number of metres or an (N,) array, got a bool"
                )));
            }
            if obj.is_instance_of::<PyFloat>() || obj.extract::<i64>().is_ok() {
                let z: f64 = obj.extract().map_err(|e| {
                    InteractionError::new_err(format!("{name}: expected a number of metres ({e})"))
                })?;
                return Ok(Depths::Uniform(z));
            }
            let (shape, data) = as_f64(obj, name, "() or (N,)", interaction_err)?;
            match shape.as_slice() {
                [] => Ok(Depths::Uniform(data.first().copied().unwrap_or(f64::NAN))),
                [_] => Ok(Depths::PerPoint(data)),
                _ => Err(InteractionError::new_err(format!(
                    "{name}: expected a scalar or shape (N,), got {}",
                    fmt_shape(&shape)
                ))),
            }
        })(),
    )
}

/// A real vector of exactly `n` values.
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<[f64; N]> {
    crate::errors::tag(
        name,
        (|| -> PyResult<[f64; N]> {
            reject_bools(obj, name)?;
            let (shape, data) = as_f64(obj, name, &format!("({N},)"), geometry_err)?;
            if shape.as_slice() != [N] {
                return Err(GeometryError::new_err(format!(
                    "{name}: expected shape ({N},), got {}",
                    fmt_shape(&shape)
                )));
            }
            let mut out = [0.0; N];
            out.copy_from_slice(&data);
            Ok(out)
        })(),
    )
}

/// A real vector of any length (weights).
pub fn weights(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Vec<f64>> {
    crate::errors::tag(
        name,
        (|| -> PyResult<Vec<f64>> {
            let (shape, data) = as_f64(obj, name, "(K,)", law_err)?;
            if shape.len() != 1 {
                return Err(LawError::new_err(format!(
                    "{name}: expected a 1-D array, got shape {}",
                    fmt_shape(&shape)
                )));
            }
            Ok(data)
        })(),
    )
}

/// A `(3, 3)` matrix.
pub fn matrix3(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Matrix3<f64>> {
    crate::errors::tag(
        name,
        (|| -> PyResult<Matrix3<f64>> {
            let (shape, data) = as_f64(obj, name, "(3, 3)", geometry_err)?;
            if shape.as_slice() != [3, 3] {
                return Err(GeometryError::new_err(format!(
                    "{name}: expected shape (3, 3), got {}",
                    fmt_shape(&shape)
                )));
            }
            Ok(Matrix3::from_row_slice(&data))
        })(),
    )
}

/// A `(4, 4)` matrix.
pub fn matrix4(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Matrix4<f64>> {
    crate::errors::tag(
        name,
        (|| -> PyResult<Matrix4<f64>> {
            let (shape, data) = as_f64(obj, name, "(4, 4)", geometry_err)?;
            if shape.as_slice() != [4, 4] {
                return Err(GeometryError::new_err(format!(
                    "{name}: expected shape (4, 4), got {}",
                    fmt_shape(&shape)
                )));
            }
            Ok(Matrix4::from_row_slice(&data))
        })(),
    )
}

/// A stack of poses `(M, 4, 4)` (or a single `(4, 4)`), for waypoints.
pub fn poses(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Vec<Matrix4<f64>>> {
    crate::errors::tag(
        name,
        (|| -> PyResult<Vec<Matrix4<f64>>> {
            let (shape, data) = as_f64(obj, name, "(M, 4, 4)", geometry_err)?;
            match shape.as_slice() {
                [_, 4, 4] => Ok(data.chunks_exact(16).map(Matrix4::from_row_slice).collect()),
                [4, 4] => Ok(vec![Matrix4::from_row_slice(&data)]),
                [0] => Ok(Vec::new()),
                _ => Err(GeometryError::new_err(format!(
                    "{name}: expected shape (M, 4, 4), got {}",
                    fmt_shape(&shape)
                ))),
            }
        })(),
    )
}

/// A non-negative integer count (e.g. `n`, `frequencies`) as `usize`, with a
/// `ValueError` subclass (made by `err`) naming the argument otherwise.
pub fn count(obj: &Bound<'_, PyAny>, name: &str, err: fn(String) -> PyErr) -> PyResult<usize> {
    crate::errors::tag(
        name,
        (|| -> PyResult<usize> {
            if obj.is_instance_of::<PyBool>() {
                return Err(err(format!("{name} must be an integer, got a bool")));
            }
            let v: i128 = obj
                .extract()
                .map_err(|_| err(format!("{name} must be an integer, got {}", describe(obj))))?;
            usize::try_from(v)
                .map_err(|_| err(format!("{name} must be a non-negative integer, got {v}")))
        })(),
    )
}

/// An optional count (None stays None).
pub fn opt_count(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    err: fn(String) -> PyErr,
) -> PyResult<Option<usize>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => count(o, name, err).map(Some),
    }
}

fn describe(obj: &Bound<'_, PyAny>) -> String {
    match obj.repr() {
        Ok(r) => {
            let s = r.to_string();
            if s.len() > 60 {
                format!(
                    "{}...",
                    &s[..s.char_indices().nth(57).map_or(s.len(), |(i, _)| i)]
                )
            } else {
                s
            }
        }
        Err(_) => "an object".to_string(),
    }
}

/// A list of DOF names from a Python sequence of str (None = all six).
pub fn dof_list(obj: Option<&Bound<'_, PyAny>>) -> PyResult<DofMask> {
    crate::errors::tag(
        "dof",
        (|| -> PyResult<DofMask> {
            match obj {
                None => Ok(DofMask::all()),
                Some(o) if o.is_none() => Ok(DofMask::all()),
                Some(o) => {
                    if o.is_instance_of::<pyo3::types::PyString>() {
                        return Err(InteractionError::new_err(format!(
                    "dof must be a list of names such as [\"tx\", \"ty\", \"tz\", \"rx\", \"rz\"], got the string {}",
                    describe(o)
                )));
                    }
                    let names: Vec<String> = o.extract().map_err(|_| {
                        InteractionError::new_err(format!(
                            "dof must be a list of names from tx, ty, tz, rx, ry, rz, got {}",
                            describe(o)
                        ))
                    })?;
                    DofMask::from_names(&names).py_err()
                }
            }
        })(),
    )
}

/// A 1-D complex128 array (descriptors).
pub fn complex_vector(
    obj: &Bound<'_, PyAny>,
    name: &'static str,
) -> PyResult<Vec<num_complex::Complex64>> {
    crate::errors::tag(
        name,
        (|| -> PyResult<Vec<num_complex::Complex64>> {
            let arr = obj
                .extract::<numpy::PyArrayLike1<'_, num_complex::Complex64, AllowTypeChange>>()
                .map_err(|_| {
                    ContourError::new_err(format!(
                        "{name}: expected a 1-D array of complex numbers of shape (N,), got {}",
                        describe(obj)
                    ))
                })?;
            let mut out = buffer(arr.len(), name)?;
            out.extend(arr.as_array().iter().copied());
            Ok(out)
        })(),
    )
}

/// A real 2-D matrix of any shape.
pub fn matrix(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<nalgebra::DMatrix<f64>> {
    crate::errors::tag(
        name,
        (|| -> PyResult<nalgebra::DMatrix<f64>> {
            let (shape, data) = as_f64(obj, name, "(R, C)", interaction_err)?;
            match shape.as_slice() {
                [r, c] => {
                    // nalgebra's copy is not fallible: check the room first
                    fsvs_core::memory::reserve(
                        name,
                        fsvs_core::memory::bytes_of::<f64>(data.len()),
                    )
                    .py_err()?;
                    Ok(nalgebra::DMatrix::from_row_slice(*r, *c, &data))
                }
                _ => Err(InteractionError::new_err(format!(
                    "{name}: expected a 2-D matrix, got shape {}",
                    fmt_shape(&shape)
                ))),
            }
        })(),
    )
}

/// `(N, 2)` float64 array from points. The data is a fallibly allocated Rust buffer
/// that numpy takes over (no allocation by numpy, which would panic on failure); a
/// refusal is a `MemoryError` naming `result`.
pub fn points_to_py<'py>(py: Python<'py>, pts: &[Point2]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut flat = buffer::<f64>(2 * pts.len(), "result")?;
    flat.extend(pts.iter().flatten());
    PyArray1::from_vec(py, flat).reshape([pts.len(), 2])
}

/// A 1-D float64 array of a vector the result owns (numpy takes the buffer over: no copy).
pub fn owned_vec_to_py(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

/// A 1-D float64 array of an `N`-sized slice, copied into a fallibly allocated buffer.
pub fn slice_to_py<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let mut out = buffer::<f64>(v.len(), "result")?;
    out.extend_from_slice(v);
    Ok(PyArray1::from_vec(py, out))
}

/// A row-major `(r, c)` float64 array from a column-major nalgebra matrix.
pub fn matrix_to_py<'py, R, C, S>(
    py: Python<'py>,
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> PyResult<Bound<'py, PyArray2<f64>>>
where
    R: nalgebra::Dim,
    C: nalgebra::Dim,
    S: nalgebra::RawStorage<f64, R, C>,
{
    let (r, c) = (m.nrows(), m.ncols());
    let mut flat = buffer::<f64>(r * c, "result")?;
    flat.extend((0..r).flat_map(|i| (0..c).map(move |j| m[(i, j)])));
    PyArray1::from_vec(py, flat).reshape([r, c])
}

/// A 1-D float64 array.
pub fn vec_to_py<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// The alignment of a law from its keyword arguments: ``correspondence`` =
/// ``"registration"`` (the default when neither is given), ``"shift"`` (the shift
/// search with ``shift_method``, default ``"affine"``) or ``"given"`` (points already
/// in the desired order); ``shift_method`` alone means ``"shift"``.
pub fn correspondence(
    correspondence: Option<&str>,
    shift_method: Option<&str>,
) -> PyResult<fsvs_core::correspondence::Correspondence> {
    use fsvs_core::correspondence::Correspondence;
    use fsvs_core::shift::ShiftMethod;
    let method = shift_method
        .map(|s| s.parse::<ShiftMethod>())
        .transpose()
        .map_err(|e| crate::errors::ShiftError::new_err(e.to_string()))?;
    match (correspondence, method) {
        (None, None) => Ok(Correspondence::default()),
        (None | Some("shift"), m) => Ok(Correspondence::Shift(m.unwrap_or(ShiftMethod::Affine))),
        (Some(name), None) => name
            .parse::<Correspondence>()
            .map_err(|e| crate::errors::LawError::new_err(format!("correspondence: {e}"))),
        (Some(name), Some(_)) => Err(crate::errors::LawError::new_err(format!(
            "shift_method applies to correspondence=\"shift\" only, got correspondence={name:?}"
        ))),
    }
}

/// ``{name: obj.name}`` for the attribute `names` of a result object (its ``get_all()``).
pub fn fields_dict<'py>(
    obj: &Bound<'py, PyAny>,
    names: &[&str],
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(obj.py());
    for name in names {
        d.set_item(*name, obj.getattr(*name)?)?;
    }
    Ok(d)
}

/// A real number argument: anything
/// ``float()`` takes except a bool (``True`` is not a gain, a tolerance or a
/// count: a `TypeError`, which pyo3 prefixes with the argument's name). An
/// integer beyond the double range rounds to ±inf, as IEEE rounding does, so the
/// core's range check names the parameter (no `OverflowError` from the conversion).
fn number(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    if obj.is_instance_of::<PyBool>() {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "expected a real number, got a bool",
        ));
    }
    match obj.extract::<f64>() {
        Ok(v) => Ok(v),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
            // only an integer overflows float(): its sign gives the infinity
            let negative = obj.lt(0).unwrap_or(false);
            Ok(if negative {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            })
        }
        Err(e) => Err(e),
    }
}

/// [`number`] for a setter or a call whose value pyo3 does not name: the
/// `TypeError` names `name`.
pub fn named_number(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    number(obj).map_err(|e| {
        Python::attach(|py| {
            if e.is_instance_of::<pyo3::exceptions::PyTypeError>(py) {
                crate::errors::with_parameter(
                    pyo3::exceptions::PyTypeError::new_err(format!("{name}: {}", e.value(py))),
                    Some(name),
                )
            } else {
                e
            }
        })
    })
}

/// A `TypeError` naming the argument: ``"{name}: expected {what}, got {obj!r}"``.
pub fn type_error(name: &str, what: &str, obj: &Bound<'_, PyAny>) -> PyErr {
    crate::errors::with_parameter(
        pyo3::exceptions::PyTypeError::new_err(format!(
            "{name}: expected {what}, got {}",
            describe(obj)
        )),
        Some(name),
    )
}

/// A string argument (a name such as ``method="affine"``): anything else is a
/// `TypeError` naming the argument.
pub fn named_str(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<String> {
    obj.extract::<String>()
        .map_err(|_| type_error(name, "a string", obj))
}

/// A bool argument (``True``/``False``, or a numpy bool): anything else is a
/// `TypeError` naming the argument.
pub fn named_bool(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<bool> {
    obj.extract::<bool>()
        .map_err(|_| type_error(name, "True or False", obj))
}

/// A `TypeError` naming `name` if `obj` is a bool, or a list, tuple or numpy array
/// that holds one (numpy would read ``[0, 0, True]`` as numbers; a bool is not a
/// coordinate, a normal or a distance).
pub fn reject_bools(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<()> {
    let has_bool = if obj.is_instance_of::<PyBool>() {
        true
    } else if let Ok(seq) = obj.cast::<pyo3::types::PyList>() {
        seq.iter().any(|v| v.is_instance_of::<PyBool>())
    } else if let Ok(seq) = obj.cast::<pyo3::types::PyTuple>() {
        seq.iter().any(|v| v.is_instance_of::<PyBool>())
    } else if let Ok(arr) = obj.cast::<numpy::PyUntypedArray>() {
        numpy::PyArrayDescrMethods::is_equiv_to(&arr.dtype(), &numpy::dtype::<bool>(obj.py()))
    } else {
        false
    };
    if has_bool {
        return Err(type_error(name, "numbers, not bools", obj));
    }
    Ok(())
}

/// `N` real numbers given as a tuple or list (``(a, b, c)``): a wrong type is a
/// `TypeError`, a wrong count an `err` (a `ValueError` subclass), both naming `name`.
pub fn number_tuple<const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    err: fn(String) -> PyErr,
) -> PyResult<[f64; N]> {
    let items: Vec<Bound<'_, PyAny>> = if let Ok(t) = obj.cast::<pyo3::types::PyTuple>() {
        t.iter().collect()
    } else if let Ok(l) = obj.cast::<pyo3::types::PyList>() {
        l.iter().collect()
    } else {
        return Err(type_error(name, &format!("a tuple of {N} numbers"), obj));
    };
    if items.len() != N {
        return Err(crate::errors::with_parameter(
            err(format!(
                "{name}: expected {N} numbers, got {} values",
                items.len()
            )),
            Some(name),
        ));
    }
    let mut out = [0.0; N];
    for (o, item) in out.iter_mut().zip(&items) {
        *o = named_number(item, name)?;
    }
    Ok(out)
}

/// The `#[pyo3(from_py_with = ...)]` extractors of the real-number arguments, one
/// per argument name ([`named_number`] under that name), so the
/// `TypeError` of a bool names the argument in its message.
pub mod arg {
    use pyo3::prelude::*;

    macro_rules! numbers {
        ($($name:ident),* $(,)?) => {$(
            #[doc = concat!("The real number `", stringify!($name), "`.")]
            pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
                crate::convert::named_number(obj, stringify!($name))
            }
        )*};
    }
    macro_rules! opt_numbers {
        ($($name:ident),* $(,)?) => {$(
            #[doc = concat!("The optional real number `", stringify!($name), "`.")]
            pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
                if obj.is_none() {
                    Ok(None)
                } else {
                    crate::convert::named_number(obj, stringify!($name)).map(Some)
                }
            }
        )*};
    }

    macro_rules! strings {
        ($($name:ident),* $(,)?) => {$(
            #[doc = concat!("The string `", stringify!($name), "`.")]
            pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<String> {
                crate::convert::named_str(obj, stringify!($name))
            }
        )*};
    }
    macro_rules! bools {
        ($($name:ident),* $(,)?) => {$(
            #[doc = concat!("The bool `", stringify!($name), "`.")]
            pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
                crate::convert::named_bool(obj, stringify!($name))
            }
        )*};
    }

    /// String arguments: anything but a `str` is a `TypeError` naming the argument.
    pub mod text {
        use pyo3::prelude::*;
        strings!(
            method,
            axes,
            model,
            interaction,
            shift_method,
            estimator,
            polarity
        );
        /// Optional strings: `None` stays `None`.
        pub mod opt {
            use pyo3::prelude::*;
            macro_rules! opt_strings {
                ($($name:ident),* $(,)?) => {$(
                    #[doc = concat!("The optional string `", stringify!($name), "`.")]
                    pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
                        if obj.is_none() {
                            Ok(None)
                        } else {
                            crate::convert::named_str(obj, stringify!($name)).map(Some)
                        }
                    }
                )*};
            }
            opt_strings!(correspondence, shift_method);
        }
    }
    /// `weight_bounds`: `None` or a `(low, high)` pair of numbers (another type is a
    /// `TypeError`, another count a `PathError`, both naming the argument).
    pub fn weight_bounds(obj: &Bound<'_, PyAny>) -> PyResult<Option<(f64, f64)>> {
        if obj.is_none() {
            return Ok(None);
        }
        let [lo, hi] = crate::convert::number_tuple::<2>(
            obj,
            "weight_bounds",
            crate::errors::PathError::new_err,
        )?;
        Ok(Some((lo, hi)))
    }

    /// `levels`: `None` or the `(dark, bright)` grey levels.
    pub fn levels(obj: &Bound<'_, PyAny>) -> PyResult<Option<(f64, f64)>> {
        if obj.is_none() {
            return Ok(None);
        }
        let [a, b] =
            crate::convert::number_tuple::<2>(obj, "levels", crate::errors::ImageError::new_err)?;
        Ok(Some((a, b)))
    }

    macro_rules! planes {
        ($($name:ident),* $(,)?) => {$(
            #[doc = concat!("`", stringify!($name), "`: `None` or `(A, B, C)` of the plane `1/Z = A·x + B·y + C`.")]
            pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<Option<(f64, f64, f64)>> {
                if obj.is_none() {
                    return Ok(None);
                }
                let [a, b, c] = crate::convert::number_tuple::<3>(
                    obj,
                    stringify!($name),
                    crate::errors::MomentError::new_err,
                )?;
                Ok(Some((a, b, c)))
            }
        )*};
    }
    /// The moment laws' planes.
    pub mod moment_plane {
        use pyo3::prelude::*;
        planes!(plane, desired_plane);
    }

    /// Bool arguments: anything but a bool is a `TypeError` naming the argument.
    pub mod flag {
        use pyo3::prelude::*;
        bools!(refine, subsample);
    }

    numbers!(
        delta,
        smooth_sigma,
        min_area,
        min_contrast,
        ambiguity,
        contour_sigma,
        foreground,
        background,
        blur_sigma,
        noise,
        max_step,
        distance,
        fx,
        fy,
        cx,
        cy,
        gain,
        rcond,
        depth,
        desired_area,
        tolerance,
        tolerance_deg,
        reach_tolerance_m,
        reach_tolerance_deg,
        regularization,
        at_zero,
        at_infinity,
        slope_at_zero,
        x,
    );
    /// Optional real numbers: `None` stays `None`.
    pub mod opt {
        use pyo3::prelude::*;
        opt_numbers!(rotation_gain, tie_tolerance, level, spacing);
    }
}
