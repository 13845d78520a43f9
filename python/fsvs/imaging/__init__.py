"""Images in the loop: render a planar target, extract its contour from the pixels.

Conventions (``docs/conventions.md``): pixels ``u = fx*x + cx``, ``v = fy*y + cy``
with the centre of pixel ``(i, j)`` (column ``i``, row ``j``) at ``u = i, v = j``
(OpenCV's and ViSP's convention); normalized image coordinates ``x = X/Z``.
Images are 2-D ``uint8`` arrays of shape ``(height, width)`` (grey levels 0..255).

Three parts; the rendering and the extraction run in the Rust core (GIL released),
OpenCV (imported lazily: ``pip install opencv-python-headless``) reads files, video
and cameras, converts colour and undistorts:

* :func:`render_target` / :func:`render_polygons`: an anti-aliased grayscale image
  of filled polygons by exact area coverage (:func:`fsvs.render_polygons`: each
  pixel's grey level from the exact fraction of its square inside the polygons),
  then an optional Gaussian blur (``blur_sigma`` pixels) and seeded Gaussian noise
  (``noise`` grey levels, drawn here with numpy).  A camera file with distortion
  coefficients renders the distorted image (:func:`fsvs.distorted_pixels`).
* :func:`contour_pixels` / :func:`extract_contour`: the outer contour of the
  target at sub-pixel precision (:func:`fsvs.contour_outline`: levels, the outer
  border of the largest 8-connected region at the mid-level, crossings and the
  integral placement along the image gradient), then (``extract_contour``)
  converted to normalized coordinates (``cv2.undistortPoints`` when the camera has
  lens distortion), put in the canonical orientation (:func:`fsvs.orient_contour`)
  and resampled to N points by arc length (:func:`fsvs.resample_contour`).
* :func:`load_camera`: a small TOML file (``[camera] fx, fy, cx, cy, width,
  height``) or an OpenCV calibration file (YAML, XML or JSON read with
  ``cv2.FileStorage``: ``camera_matrix``, ``image_width``, ``image_height`` and
  optionally ``distortion_coefficients``).

:class:`ImageSensor` ties them together for the simulator's ``features = "image"``
and :func:`velocity_from_contours` runs one control step on two extracted contours
(the ``fsvs velocity`` and ``fsvs track`` commands).  ``docs/images.md`` documents
the pipeline, its measured accuracy and a noise and blur study.
"""

from .._fsvs import (  # noqa: F401 - the API of the former module
    MAX_RENDER_PIXELS,
    PBVS,
    AmbiguousContourError,
    BorderContactError,
    CameraIntrinsics,
    CorrespondenceFreeIBVS,
    ImageError,
    MomentsServo,
    NoContourError,
    NormalContourIBVS,
    RenderError,
    StraightLineServo,
    contour_normals,
    contour_outline,
    distorted_pixels,
    orient_contour,
    project_points,
    resample_contour,
)
from ..geometry import plane_depths  # noqa: F401
from .camera_file import (  # noqa: F401 - the API of the former module
    CameraFile,
    CameraFileError,
    ImageReadError,
    camera_tuple,
    load_camera,
    read_image,
    require_cv2,
)
from .extract import (  # noqa: F401 - the API of the former module
    ContourPixels,
    anchor_contour,
    contour_pixels,
    extract_contour,
    pixels_to_normalized,
)
from .laws import (  # noqa: F401 - the API of the former module
    CORRESPONDENCE_LAWS,
    IMAGE_REGISTRATION_FACTOR,
    VELOCITY_METHODS,
    ContourLaw,
    check_velocity_method,
    velocity_from_contours,
)
from .render import (  # noqa: F401 - the API of the former module
    DEFAULT_BACKGROUND,
    DEFAULT_FOREGROUND,
    edge_slope,
    grey_noise_for_pixel_sigma,
    project_pixels,
    render_polygons,
    render_target,
)
from .sensor import ImageSensor  # noqa: F401

__all__ = [
    "AmbiguousContourError",
    "BorderContactError",
    "CameraFile",
    "CameraFileError",
    "ImageError",
    "ImageReadError",
    "ImageSensor",
    "NoContourError",
    "NormalContourIBVS",
    "RenderError",
    "VELOCITY_METHODS",
    "IMAGE_REGISTRATION_FACTOR",
    "anchor_contour",
    "contour_normals",
    "contour_pixels",
    "edge_slope",
    "extract_contour",
    "grey_noise_for_pixel_sigma",
    "load_camera",
    "plane_depths",
    "read_image",
    "render_polygons",
    "render_target",
    "require_cv2",
    "velocity_from_contours",
    "ContourLaw",
    "CORRESPONDENCE_LAWS",
    "check_velocity_method",
]
