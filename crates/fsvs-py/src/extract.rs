//! Bindings: the sub-pixel outer contour of a target in a grey image.

use fsvs_core::image::extract::{ContourExtractor, ExtractOptions, Outline, Polarity, Refinement};
use fsvs_core::image::{ImageView, Sample};
use numpy::ndarray::ArrayView2;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::convert::points_to_py;
use crate::errors::ImageError;

thread_local! {
    /// One extractor per thread: its histograms, buffers and FFT plans are reused
    /// from call to call (a camera loop extracts from every frame).
    static EXTRACTOR: std::cell::RefCell<ContourExtractor> =
        std::cell::RefCell::new(ContourExtractor::new());
}

/// Runs the extraction on a 2-D array view: zero-copy when it is C-contiguous.
fn run<T: Sample + numpy::Element>(
    py: Python<'_>,
    array: &PyReadonlyArray2<'_, T>,
    options: &ExtractOptions,
) -> PyResult<Outline> {
    let view: ArrayView2<'_, T> = array.as_array();
    let (h, w) = (view.nrows(), view.ncols());
    let copy;
    let data: &[T] = match view.as_slice() {
        Some(s) => s,
        None => {
            copy = view.as_standard_layout().into_owned();
            copy.as_slice().unwrap_or(&[])
        }
    };
    crate::interrupt::detach(py, || {
        let image = ImageView::contiguous(data, w, h)?;
        EXTRACTOR.with(|e| match e.try_borrow_mut() {
            Ok(mut extractor) => extractor.extract(image, options),
            Err(_) => ContourExtractor::new().extract(image, options),
        })
    })
}

fn parse_polarity(value: &str) -> PyResult<Polarity> {
    match value {
        "auto" => Ok(Polarity::Auto),
        "dark" => Ok(Polarity::Dark),
        "bright" => Ok(Polarity::Bright),
        other => Err(crate::errors::raise::<ImageError>(
            format!("polarity: expected 'auto', 'dark' or 'bright', got {other:?}"),
            Some("polarity"),
        )),
    }
}

fn parse_refinement(value: &str) -> PyResult<Refinement> {
    match value {
        "integral" => Ok(Refinement::Integral),
        "crossing" => Ok(Refinement::Crossing),
        "none" => Ok(Refinement::None),
        other => Err(crate::errors::raise::<ImageError>(
            format!("method: expected 'integral', 'crossing' or 'none', got {other:?}"),
            Some("method"),
        )),
    }
}

/// The (points, boundary, threshold, dark, bright, area, dark_target, refined) tuple.
type OutlineTuple<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i32>>,
    f64,
    f64,
    f64,
    f64,
    bool,
    f64,
);

/// The outer contour of the target in a grey image, at sub-pixel precision (pixels).
///
/// ``image``: a 2-D ``uint8``, ``uint16`` or ``float32`` array (read without a copy when
/// C-contiguous). ``method``: ``"integral"`` (crossings, then the integral of the edge
/// profile), ``"crossing"`` or ``"none"`` (the border pixels). The other keywords are
/// those of :func:`fsvs.imaging.contour_pixels`. Returns ``(points (M, 2) float64,
/// boundary (K, 2) int32, threshold, dark, bright, area, dark_target, refined)``.
/// Raises ``ImageError`` (bad image or option), ``NoContourError``,
/// ``AmbiguousContourError`` or ``BorderContactError``.
#[pyfunction]
#[pyo3(signature = (image, *, level=None, levels=None, polarity = String::from("auto"), smooth_sigma=0.0, min_area=20.0, min_contrast=10.0, ambiguity=0.9, method = String::from("integral"), spacing=Some(0.5), contour_sigma=0.5), text_signature = "(image, *, level=None, levels=None, polarity='auto', smooth_sigma=0.0, min_area=20.0, min_contrast=10.0, ambiguity=0.9, method='integral', spacing=0.5, contour_sigma=0.5)")]
#[allow(clippy::too_many_arguments)]
pub fn contour_outline<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::opt::level)] level: Option<f64>,
    #[pyo3(from_py_with = crate::convert::arg::levels)] levels: Option<(f64, f64)>,
    #[pyo3(from_py_with = crate::convert::arg::text::polarity)] polarity: String,
    #[pyo3(from_py_with = crate::convert::arg::smooth_sigma)] smooth_sigma: f64,
    #[pyo3(from_py_with = crate::convert::arg::min_area)] min_area: f64,
    #[pyo3(from_py_with = crate::convert::arg::min_contrast)] min_contrast: f64,
    #[pyo3(from_py_with = crate::convert::arg::ambiguity)] ambiguity: f64,
    #[pyo3(from_py_with = crate::convert::arg::text::method)] method: String,
    #[pyo3(from_py_with = crate::convert::arg::opt::spacing)] spacing: Option<f64>,
    #[pyo3(from_py_with = crate::convert::arg::contour_sigma)] contour_sigma: f64,
) -> PyResult<OutlineTuple<'py>> {
    let options = ExtractOptions {
        level,
        levels,
        polarity: parse_polarity(&polarity)?,
        smooth_sigma,
        min_area,
        min_contrast,
        ambiguity,
        refinement: parse_refinement(&method)?,
        spacing,
        contour_sigma,
    };
    let outline = if let Ok(a) = image.extract::<PyReadonlyArray2<'py, u8>>() {
        run(py, &a, &options)?
    } else if let Ok(a) = image.extract::<PyReadonlyArray2<'py, u16>>() {
        run(py, &a, &options)?
    } else if let Ok(a) = image.extract::<PyReadonlyArray2<'py, f32>>() {
        run(py, &a, &options)?
    } else {
        let what = match image.cast::<numpy::PyUntypedArray>() {
            Ok(a) => format!("a {}-D array of {}", a.ndim(), a.dtype()),
            Err(_) => format!("{}", image.get_type().name()?),
        };
        return Err(crate::errors::raise::<ImageError>(
            format!("image: expected a 2-D uint8, uint16 or float32 array, got {what}"),
            Some("image"),
        ));
    };
    let boundary: Vec<i32> = outline.boundary.iter().flat_map(|p| [p[0], p[1]]).collect();
    let rows = outline.boundary.len();
    let boundary = PyArray1::from_vec(py, boundary).reshape([rows, 2])?;
    Ok((
        points_to_py(py, &outline.points)?,
        boundary,
        outline.threshold,
        outline.dark,
        outline.bright,
        outline.area,
        outline.dark_target,
        outline.refined,
    ))
}
