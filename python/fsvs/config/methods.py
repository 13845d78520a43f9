"""The names a scenario file takes: methods, shapes, modes, and the keys of each method.

See ``docs/scenarios.md`` for what each means.
"""

from __future__ import annotations

METHODS = (
    "ibvs",
    "fourier-ibvs",
    "correspondence-free",
    "straight-line",
    "path-following",
    "pbvs",
    "moments",
)
#: Methods whose law takes an ``[adaptive_gain]`` schedule: every one (the core's servo
#: base applies a constant or an adaptive gain for every law; docs/conventions.md).
ADAPTIVE_GAIN_METHODS = METHODS
#: Where PBVS takes the camera pose: ``contour`` (the registration of the current onto
#: the desired contour, no correspondence; the default), ``simulator`` (the true pose) or
#: ``homography`` (the homography of the true point correspondence).
POSE_SOURCES = ("contour", "simulator", "homography")
#: How straight-line and path-following pair the current points with the desired
#: ones: ``estimated`` (the contour registration; path following also takes its pose
#: from it) or ``true`` (the simulator's correspondence, and its pose).
CORRESPONDENCES = ("estimated", "true")
#: Methods whose law compares points one to one and so needs a correspondence.
CORRESPONDENCE_METHODS = ("straight-line", "path-following")
#: Methods whose law registers the current contour onto the desired one (from an
#: image they get the denser sampling, docs/images.md).
REGISTERING_METHODS = ("straight-line", "path-following", "pbvs")
#: Methods that run from an extracted contour (``features = "image"``).
IMAGE_METHODS = ("correspondence-free", "straight-line", "path-following", "pbvs", "moments")
SHAPES = ("circle", "ellipse", "rectangle", "star", "flower", "blob", "points")
INTERACTIONS = ("desired", "current", "mean")
DOF_NAMES = ("tx", "ty", "tz", "rx", "ry", "rz")
FEATURES = ("points", "image")
SHIFT_METHODS = ("affine", "similarity", "phase")
DEPTH_MODES = ("desired", "true")

#: Target keys that every shape accepts, and the extra keys of each shape.
TARGET_COMMON = ("shape", "n_points", "sample_offset")
TARGET_SHAPE_KEYS: dict[str, tuple[str, ...]] = {
    "circle": ("size",),
    "ellipse": ("size", "aspect"),
    "rectangle": ("size", "aspect"),
    "star": ("size", "petals", "inner"),
    "flower": ("size", "petals", "amplitude"),
    "blob": ("size", "seed"),
    "points": ("points",),
}
TARGET_ALL = TARGET_COMMON + ("size", "seed", "petals", "amplitude", "inner", "aspect", "points")

#: The methods that each method-specific top-level key belongs to.
METHOD_ONLY: dict[str, tuple[str, ...]] = {
    "rotation_gain": ("straight-line",),
    "shift_method": ("correspondence-free",),
    "frequencies": ("fourier-ibvs",),
    "pose_source": ("pbvs",),
    "correspondence": CORRESPONDENCE_METHODS,
}
#: ``[image] error``: the correspondence-free law's error on the extracted contour.
IMAGE_ERRORS = ("normal", "points")
