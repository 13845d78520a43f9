"""Camera files and image files: intrinsics from TOML or OpenCV calibration files.

:func:`load_camera` reads a small TOML file (``[camera] fx, fy, cx, cy, width,
height``) or an OpenCV calibration file (YAML, XML or JSON via
``cv2.FileStorage``); :func:`read_image` reads an image as grey levels.  OpenCV is
imported lazily (:func:`require_cv2`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np
import numpy.typing as npt

from .._fsvs import (
    CameraIntrinsics,
    ImageError,
)

Array = npt.NDArray[np.float64]


# --------------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------------


# ImageError (a ValueError), NoContourError, AmbiguousContourError, BorderContactError
# and RenderError are raised by the core (fsvs._fsvs) and re-exported here.


class ImageReadError(ImageError):
    """An image or video file cannot be read; ``path`` names it."""

    def __init__(self, path: Union[str, Path], reason: str) -> None:
        self.path = str(path)
        super().__init__(f"{self.path}: {reason}")


class CameraFileError(ImageError):
    """An invalid camera file; ``path`` names it, ``key`` the entry at fault (or None)."""

    def __init__(self, path: Union[str, Path], key: Optional[str], reason: str) -> None:
        self.path = str(path)
        self.key = key
        super().__init__(f"{self.path}: {key}: {reason}" if key else f"{self.path}: {reason}")


def require_cv2() -> Any:
    """Import OpenCV, or raise :class:`ImportError` saying how to install it."""
    try:
        import cv2
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            "reading image files, videos and cameras needs OpenCV: "
            'pip install ".[image]" (or: pip install opencv-python-headless)'
        ) from err
    return cv2


# --------------------------------------------------------------------------------------------
# Cameras
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CameraFile:
    """Intrinsics and image size read by :func:`load_camera`.

    ``distortion`` holds OpenCV's distortion coefficients (``k1, k2, p1, p2[, k3...]``)
    when the file has non-zero ones, else ``None``.
    """

    intrinsics: CameraIntrinsics
    width: int
    height: int
    distortion: Optional[Array] = None

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)`` in pixels."""
        return (self.width, self.height)

    @property
    def matrix(self) -> Array:
        """The 3x3 camera matrix ``K``."""
        k = self.intrinsics
        return np.array([[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])


def _camera_from_numbers(
    path: str,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    width: int,
    height: int,
    distortion: Optional[Array] = None,
) -> CameraFile:
    try:
        intrinsics = CameraIntrinsics(fx, fy, cx, cy)
    except ValueError as err:
        raise CameraFileError(path, "camera_matrix", str(err)) from None
    if distortion is not None and not np.any(distortion != 0.0):
        distortion = None
    return CameraFile(intrinsics, int(width), int(height), distortion)


def _load_camera_toml(path: Path) -> CameraFile:
    from ..config.scenario import parse_camera
    from ..config.schema import ScenarioError, Table, read_scenario_dict

    try:
        data = read_scenario_dict(path)
        if "camera" not in data:
            raise CameraFileError(path, "camera", "missing required table [camera]")
        camera = parse_camera(Table(data, "", str(path)))
    except ScenarioError as err:
        raise CameraFileError(path, err.key, err.reason) from None
    return _camera_from_numbers(
        str(path), camera.fx, camera.fy, camera.cx, camera.cy, camera.width, camera.height
    )


def _load_camera_opencv(path: Path) -> CameraFile:
    cv2 = require_cv2()
    source = str(path)
    if not path.is_file():
        raise CameraFileError(path, None, "no such file")
    try:
        storage = cv2.FileStorage(source, cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as err:
        # (OpenCV 5 raises a SystemError whose cause is the cv2.error)
        cause = err.__cause__ if err.__cause__ is not None else err
        detail = str(getattr(cause, "msg", "") or cause).strip()
        raise CameraFileError(
            path, None, f"not a readable OpenCV YAML/XML/JSON file ({detail})"
        ) from None
    try:
        if not storage.isOpened():
            raise CameraFileError(path, None, "cannot open as an OpenCV YAML/XML/JSON file")
        node = storage.getNode("camera_matrix")
        if node.empty():
            raise CameraFileError(path, "camera_matrix", "missing (a 3x3 matrix is expected)")
        matrix = node.mat()
        if matrix is None or matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)):
            shape = None if matrix is None else matrix.shape
            raise CameraFileError(path, "camera_matrix", f"expected a 3x3 matrix, got {shape}")
        size = []
        for key in ("image_width", "image_height"):
            item = storage.getNode(key)
            if item.empty() or not item.isInt() or int(item.real()) < 1:
                raise CameraFileError(path, key, "expected a positive integer (pixels)")
            size.append(int(item.real()))
        distortion = None
        item = storage.getNode("distortion_coefficients")
        if not item.empty():
            coefficients = item.mat()
            if coefficients is None or not np.all(np.isfinite(coefficients)):
                raise CameraFileError(path, "distortion_coefficients", "expected finite numbers")
            distortion = np.asarray(coefficients, dtype=np.float64).reshape(-1)
            if distortion.size not in (4, 5, 8, 12, 14):
                raise CameraFileError(
                    path,
                    "distortion_coefficients",
                    f"expected 4, 5, 8, 12 or 14 coefficients, got {distortion.size}",
                )
    finally:
        storage.release()
    if abs(matrix[0, 1]) > 1e-9 * abs(matrix[0, 0]) or np.any(matrix[2] != (0.0, 0.0, 1.0)):
        raise CameraFileError(
            path, "camera_matrix", "expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)"
        )
    return _camera_from_numbers(
        source,
        float(matrix[0, 0]),
        float(matrix[1, 1]),
        float(matrix[0, 2]),
        float(matrix[1, 2]),
        size[0],
        size[1],
        distortion,
    )


def load_camera(path: Union[str, Path]) -> CameraFile:
    """Read a camera file: TOML (``.toml``) or OpenCV's calibration output (other names).

    TOML: a ``[camera]`` table with ``fx, fy, cx, cy`` (pixels) and ``width, height``
    (integers), exactly as in a scenario file.  OpenCV (``cv2.FileStorage``: YAML,
    XML or JSON, e.g. what ``calibrateCamera`` samples write): ``camera_matrix``
    (3x3), ``image_width``, ``image_height`` and optionally
    ``distortion_coefficients``.  Raises :class:`CameraFileError` naming the file
    and the key.
    """
    p = Path(path)
    if p.is_dir():
        raise CameraFileError(p, None, "is a directory, not a camera file")
    if p.suffix.lower() == ".toml":
        return _load_camera_toml(p)
    return _load_camera_opencv(p)


def camera_tuple(
    camera: Union[CameraFile, tuple[CameraIntrinsics, int, int]],
) -> tuple[CameraIntrinsics, int, int]:
    if isinstance(camera, CameraFile):
        return camera.intrinsics, camera.width, camera.height
    intrinsics, width, height = camera
    return intrinsics, int(width), int(height)


def read_image(path: Union[str, Path]) -> npt.NDArray[Union[np.uint8, np.uint16]]:
    """A grayscale image from a file (``cv2.imread``) at its full depth: ``uint8``, or
    ``uint16`` for a 16-bit file (e.g. a machine-vision camera's 12-bit data), which
    the extraction takes as it is; :class:`ImageReadError` if it cannot be read."""
    cv2 = require_cv2()
    p = Path(path)
    if p.is_dir():
        raise ImageReadError(p, "is a directory, not an image file")
    if not p.is_file():
        raise ImageReadError(p, "no such file")
    image = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE | cv2.IMREAD_ANYDEPTH)
    if image is None:
        raise ImageReadError(p, "cannot read the file as an image (PNG, JPEG, TIFF, ...)")
    image = np.asarray(image)
    if image.dtype not in (np.uint8, np.uint16):  # e.g. a float TIFF: 8 bits as before
        image = np.asarray(cv2.imread(str(p), cv2.IMREAD_GRAYSCALE), dtype=np.uint8)
    return image
