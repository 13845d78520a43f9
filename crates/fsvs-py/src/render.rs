//! Bindings: anti-aliased polygon rendering and distorted target polygons.

use fsvs_core::image::distortion::{distorted_pixels as core_distorted_pixels, Distortion};
use fsvs_core::image::render::{Noise, RenderOptions, Renderer};
use fsvs_core::Point2;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::camera::CameraIntrinsics;
use crate::convert::{count, points, points_to_py, weights};
use crate::errors::RenderError;

thread_local! {
    /// One renderer per thread: its coverage and blur buffers are reused from call
    /// to call (a simulated camera renders every step).
    static RENDERER: std::cell::RefCell<Renderer> = std::cell::RefCell::new(Renderer::new());
}

fn render_err(msg: String) -> PyErr {
    RenderError::new_err(msg)
}

/// The polygons: one `(M, 2)` array or a sequence of them.
fn polygons(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Vec<Point2>>> {
    let single = points(obj, "polygons").ok().filter(|p| !p.is_empty());
    if let Some(p) = single {
        return Ok(vec![p]);
    }
    let mut out = Vec::new();
    for (k, item) in obj
        .try_iter()
        .map_err(|_| {
            RenderError::new_err("polygons: expected an (M, 2) array or a sequence of them")
        })?
        .enumerate()
    {
        let item = item?;
        let poly = points(&item, "polygon").map_err(|e| {
            crate::errors::raise::<RenderError>(
                format!("polygons: polygon {k}: {}", e.value(item.py())),
                Some("polygons"),
            )
        })?;
        out.push(poly);
    }
    Ok(out)
}

/// A ``(height, width)`` uint8 image of the union of filled polygons (pixel vertices).
///
/// Exact area coverage ``c`` of each pixel's square, grey level ``background +
/// (foreground - background)*c``, a Gaussian blur of ``blur_sigma`` pixels
/// (replicated borders), ``noise * draws`` added (``noise``: grey levels; ``draws``:
/// ``(height, width)`` float32 standard normal draws, needed when ``noise > 0``;
/// :func:`fsvs.imaging.render_polygons` draws them from a seed), rounded half to
/// even and clipped to 0..255. Raises ``RenderError`` naming the bad argument.
#[pyfunction]
#[pyo3(signature = (polygons, width, height, *, foreground=50.0, background=200.0,
    blur_sigma=0.0, noise=0.0, draws=None))]
#[allow(clippy::too_many_arguments)]
pub fn render_polygons<'py>(
    py: Python<'py>,
    polygons: &Bound<'py, PyAny>,
    width: &Bound<'py, PyAny>,
    height: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::foreground)] foreground: f64,
    #[pyo3(from_py_with = crate::convert::arg::background)] background: f64,
    #[pyo3(from_py_with = crate::convert::arg::blur_sigma)] blur_sigma: f64,
    #[pyo3(from_py_with = crate::convert::arg::noise)] noise: f64,
    draws: Option<PyReadonlyArray2<'py, f32>>,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let polys = self::polygons(polygons)?;
    let w = count(width, "size: width", render_err)?;
    let h = count(height, "size: height", render_err)?;
    let options = RenderOptions {
        foreground,
        background,
        blur_sigma,
    };
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(crate::errors::raise::<RenderError>(
            format!("noise: expected noise >= 0 (grey levels), got {noise}"),
            Some("noise"),
        ));
    }
    let draws: Option<Vec<f32>> = match (&draws, noise > 0.0) {
        (Some(a), true) => {
            if a.shape() != [h, w] {
                return Err(crate::errors::raise::<RenderError>(
                    format!(
                        "draws: expected ({h}, {w}) standard normal draws, got {:?}",
                        a.shape()
                    ),
                    Some("draws"),
                ));
            }
            Some(a.as_array().iter().copied().collect())
        }
        (None, true) => {
            return Err(RenderError::new_err(
                "draws: noise > 0 needs the (height, width) standard normal draws \
                 (fsvs.imaging.render_polygons draws them from a seed)",
            ))
        }
        (_, false) => None,
    };
    let pixels = crate::interrupt::detach(py, || {
        let refs: Vec<&[Point2]> = polys.iter().map(Vec::as_slice).collect();
        let noise = draws.as_deref().map(|d| Noise {
            draws: d,
            sigma: noise,
        });
        RENDERER.with(|r| match r.try_borrow_mut() {
            Ok(mut renderer) => renderer.render_image(&refs, w, h, &options, noise),
            Err(_) => Renderer::new().render_image(&refs, w, h, &options, noise),
        })
    })?;
    PyArray1::from_vec(py, pixels).reshape([h, w])
}

/// The pixels ``(M, 2)`` of a closed normalized polygon ``points`` ``(N, 2)`` seen
/// through OpenCV's lens distortion (``coefficients``: ``k1, k2, p1, p2[, k3[, k4,
/// k5, k6]]``): each edge cut into pieces of at most ``max_step`` pixels, then
/// distorted (``docs/images.md``). Raises ``RenderError``.
#[pyfunction]
#[pyo3(signature = (points, intrinsics, coefficients, max_step=1.0))]
pub fn distorted_pixels<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    intrinsics: &Bound<'py, CameraIntrinsics>,
    coefficients: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::max_step)] max_step: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pts = self::points(points, "points")
        .map_err(|e| RenderError::new_err(e.value(py).to_string()))?;
    let coefficients = weights(coefficients, "coefficients")
        .map_err(|e| RenderError::new_err(e.value(py).to_string()))?;
    let camera = intrinsics.get().inner;
    let out = crate::interrupt::detach(py, || {
        let model = Distortion::new(&coefficients)?;
        core_distorted_pixels(&pts, &camera, &model, max_step)
    })?;
    points_to_py(py, &out)
}
