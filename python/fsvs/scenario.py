"""Scenario files: strict parsing and validation of the TOML format.

A scenario describes one simulated servoing run (see ``docs/scenarios.md`` for
every key).  :func:`load_scenario` reads a file, :func:`scenario_from_dict`
validates an already parsed mapping.  Every problem raises
:class:`ScenarioError`, a :class:`ValueError` whose message names the file, the
dotted key (``camera.fx``) and what was expected.

Units and frames: lengths in metres, angles of pose vectors in degrees (theta-u),
focal lengths and image sizes in pixels, ``dt`` in seconds, velocities in m/s and
rad/s.  A pose vector ``[tx, ty, tz, tux, tuy, tuz]`` is ``cMo`` (the target in
the camera frame) or ``cdMc`` (the start camera in the desired camera frame).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

from ._fsvs import CameraError, CameraIntrinsics

try:
    import tomllib as _toml
except ModuleNotFoundError:  # Python < 3.11
    try:
        import tomli as _toml  # type: ignore[no-redef, import-not-found, unused-ignore]
    except ModuleNotFoundError:  # pragma: no cover - depends on the interpreter
        _toml = None  # type: ignore[assignment]

__all__ = [
    "DEPTH_MODES",
    "DOF_NAMES",
    "FEATURES",
    "CORRESPONDENCES",
    "CORRESPONDENCE_METHODS",
    "IMAGE_METHODS",
    "INTERACTIONS",
    "METHODS",
    "METHOD_ONLY",
    "POSE_SOURCES",
    "REGISTERING_METHODS",
    "SHAPES",
    "SHIFT_METHODS",
    "Camera",
    "ImageSpec",
    "PathSpec",
    "Scenario",
    "ScenarioError",
    "Target",
    "builtin_scenario_path",
    "builtin_scenarios",
    "load_scenario",
    "read_scenario_dict",
    "scenario_from_dict",
    "with_method",
]

METHODS = (
    "ibvs",
    "fourier-ibvs",
    "correspondence-free",
    "straight-line",
    "path-following",
    "pbvs",
    "moments",
)
#: Methods whose law takes an ``[adaptive_gain]`` schedule.
ADAPTIVE_GAIN_METHODS = ("ibvs", "fourier-ibvs", "correspondence-free")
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
_TARGET_COMMON = ("shape", "n_points", "sample_offset")
_TARGET_SHAPE_KEYS: dict[str, tuple[str, ...]] = {
    "circle": ("size",),
    "ellipse": ("size", "aspect"),
    "rectangle": ("size", "aspect"),
    "star": ("size", "petals", "inner"),
    "flower": ("size", "petals", "amplitude"),
    "blob": ("size", "seed"),
    "points": ("points",),
}
_TARGET_ALL = _TARGET_COMMON + ("size", "seed", "petals", "amplitude", "inner", "aspect", "points")

_TOP_KEYS = (
    "name",
    "method",
    "dof",
    "gain",
    "dt",
    "max_iterations",
    "tolerance",
    "interaction",
    "depth",
    "features",
    "seed",
    "max_velocity",
    "rotation_gain",
    "shift_method",
    "frequencies",
    "pose_source",
    "correspondence",
    "camera",
    "target",
    "desired",
    "start",
    "noise",
    "path",
    "image",
    "adaptive_gain",
)
_TABLE_KEYS = ("camera", "target", "desired", "start", "noise", "path", "image", "adaptive_gain")
_ADAPTIVE_GAIN_KEYS = ("at_zero", "at_infinity", "slope_at_zero")
_CAMERA_KEYS = ("fx", "fy", "cx", "cy", "width", "height")
_PATH_KEYS = (
    "waypoints",
    "reach_tolerance_m",
    "reach_tolerance_deg",
    "regularization",
    "weight_bounds",
)

#: The methods that each method-specific top-level key belongs to.
METHOD_ONLY: dict[str, tuple[str, ...]] = {
    "rotation_gain": ("straight-line",),
    "shift_method": ("correspondence-free",),
    "frequencies": ("fourier-ibvs",),
    "pose_source": ("pbvs",),
    "correspondence": CORRESPONDENCE_METHODS,
}

Pose = tuple[float, float, float, float, float, float]


class ScenarioError(ValueError):
    """An invalid scenario: the file, the dotted key and what was expected.

    ``str(error)`` is ``"<path>: <key>: <reason>"`` (or ``"<path>: <reason>"``
    when the problem is not tied to one key, e.g. a missing file).
    """

    def __init__(self, path: Union[str, Path], key: Optional[str], reason: str) -> None:
        self.path = str(path)
        self.key = key
        self.reason = reason
        text = f"{self.path}: {key}: {reason}" if key else f"{self.path}: {reason}"
        super().__init__(text)


@dataclass(frozen=True)
class Camera:
    """Pinhole camera: ``u = fx*x + cx``, ``v = fy*y + cy`` (pixels), image size in pixels."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int


@dataclass(frozen=True)
class Target:
    """A closed planar contour in the target plane z = 0 (object frame, metres).

    ``points`` is only set for ``shape = "points"``.  ``sample_offset`` shifts
    the listing of the desired contour (see :class:`Scenario`).
    """

    shape: str
    n_points: int = 100
    size: float = 0.1
    seed: int = 0
    petals: int = 5
    amplitude: float = 0.3
    inner: float = 0.5
    aspect: float = 0.6
    points: Optional[tuple[tuple[float, float], ...]] = None
    sample_offset: int = 0


@dataclass(frozen=True)
class PathSpec:
    """Path following: waypoints are ``cdMc`` pose vectors (metres, degrees), then the goal."""

    waypoints: tuple[Pose, ...]
    reach_tolerance_m: float = 0.005
    reach_tolerance_deg: float = 1.0
    regularization: float = 1e-8
    #: ``(lo, hi)`` with ``lo <= 1 <= hi``: every weight is kept in the box; None = unbounded.
    weight_bounds: Optional[tuple[float, float]] = None


#: Keys of the ``[image]`` table (``features = "image"`` only).
_IMAGE_KEYS = (
    "blur_sigma",
    "noise",
    "supersample",
    "foreground",
    "background",
    "smooth_sigma",
    "error",
)
#: ``[image] error``: the correspondence-free law's error on the extracted contour.
IMAGE_ERRORS = ("normal", "points")


@dataclass(frozen=True)
class ImageSpec:
    """``features = "image"``: how the camera image is rendered and read (``docs/images.md``).

    ``blur_sigma``: Gaussian blur of the render (pixels); ``noise``: Gaussian image
    noise (grey levels; ``[noise] pixel_sigma`` is the alternative, converted with
    :func:`fsvs.imaging.grey_noise_for_pixel_sigma`); ``supersample``: no effect (the
    rendering computes the exact area coverage; accepted for older files);
    ``foreground`` / ``background``: grey levels of the target and the rest
    (0..255); ``smooth_sigma``: Gaussian pre-smoothing of the extraction (pixels);
    ``error``: ``"normal"`` (the correspondence-free law servoes the error along the
    contour normals, :class:`fsvs.imaging.NormalContourIBVS`) or ``"points"``
    (:class:`fsvs.CorrespondenceFreeIBVS` with ``subsample=True``).
    """

    blur_sigma: float = 0.0
    noise: float = 0.0
    supersample: int = 8
    foreground: float = 50.0
    background: float = 200.0
    smooth_sigma: float = 0.0
    error: str = "normal"


@dataclass(frozen=True)
class Scenario:
    """One validated simulated run.

    Poses are pose vectors ``[tx, ty, tz, tux, tuy, tuz]`` (metres, degrees):
    ``desired_cMo`` is the target in the desired camera frame; exactly one of
    ``start_cMo`` (target in the start camera frame) and ``start_cdMc`` (start
    camera in the desired camera frame) is set.  ``depth`` is ``"desired"``,
    ``"true"`` or a constant depth in metres.  ``max_velocity`` is
    ``(linear m/s, angular rad/s)`` or ``None`` for no saturation.
    ``source`` is the file the scenario came from (``"<dict>"`` otherwise).
    """

    name: str
    method: str
    camera: Camera
    target: Target
    desired_cMo: Pose
    start_cMo: Optional[Pose] = None
    start_cdMc: Optional[Pose] = None
    dof: tuple[str, ...] = DOF_NAMES
    gain: float = 0.5
    dt: float = 0.04
    max_iterations: int = 2000
    tolerance: float = 1e-5
    interaction: str = "desired"
    depth: Union[str, float] = "desired"
    features: str = "points"
    seed: int = 0
    pixel_sigma: float = 0.0
    max_velocity: Optional[tuple[float, float]] = None
    rotation_gain: Optional[float] = None
    shift_method: str = "affine"
    frequencies: Optional[int] = None
    path: Optional[PathSpec] = None
    image: Optional[ImageSpec] = None
    adaptive_gain: Optional[tuple[float, float, float]] = None
    pose_source: str = "contour"
    correspondence: str = "estimated"
    source: str = "<dict>"

    @property
    def true_shift(self) -> int:
        """The shift in DESIGN's convention: ``sample_offset mod n_points``."""
        return self.target.sample_offset % self.target.n_points


# --------------------------------------------------------------------------------------------
# Reading and validating
# --------------------------------------------------------------------------------------------

_MISSING = object()


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, int):
        return f"integer {value}"
    if isinstance(value, float):
        return f"number {value!r}"
    if isinstance(value, str):
        return f"string {value!r}"
    if isinstance(value, (list, tuple)):
        return f"an array of length {len(value)}"
    if isinstance(value, Mapping):
        return "a table"
    return type(value).__name__


class _Table:
    """A TOML table being validated; ``prefix`` is its dotted name ('' at the top)."""

    def __init__(self, data: Mapping[str, Any], prefix: str, source: str) -> None:
        self.data = data
        self.prefix = prefix
        self.source = source

    def key(self, name: str) -> str:
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: Optional[str], reason: str) -> ScenarioError:
        key = self.key(name) if name is not None else (self.prefix or None)
        return ScenarioError(self.source, key, reason)

    def check_keys(self, allowed: Sequence[str]) -> None:
        for name in self.data:
            if name not in allowed:
                close = difflib.get_close_matches(str(name), allowed, n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                raise self.error(
                    str(name), f"unknown key{hint}; expected one of: {', '.join(allowed)}"
                )

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        if name in self.data:
            return self.data[name]
        if default is _MISSING:
            raise self.error(name, "missing required key")
        return default

    def number(
        self,
        name: str,
        default: Any = _MISSING,
        *,
        minimum: Optional[float] = None,
        strict_minimum: bool = True,
        maximum: Optional[float] = None,
        strict_maximum: bool = True,
        what: str = "a number",
    ) -> float:
        value = self.raw(name, default)
        if name not in self.data:
            return float(value)
        return _check_number(
            value,
            lambda reason: self.error(name, reason),
            minimum=minimum,
            strict_minimum=strict_minimum,
            maximum=maximum,
            strict_maximum=strict_maximum,
            what=what,
        )

    def integer(
        self,
        name: str,
        default: Any = _MISSING,
        *,
        minimum: Optional[int] = None,
        what: str = "an integer",
    ) -> int:
        value = self.raw(name, default)
        if name not in self.data:
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected {what}, got {_type_name(value)}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"expected {what}, got {value}")
        return int(value)

    def choice(self, name: str, choices: Sequence[str], default: Any = _MISSING) -> str:
        value = self.raw(name, default)
        options = " | ".join(f"'{c}'" for c in choices)
        if not isinstance(value, str):
            raise self.error(name, f"expected one of {options}, got {_type_name(value)}")
        if value not in choices:
            close = difflib.get_close_matches(value, choices, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise self.error(name, f"expected one of {options}, got '{value}'{hint}")
        return value

    def table(self, name: str, required: bool = True) -> Optional[_Table]:
        if name not in self.data:
            if required:
                raise self.error(name, "missing required table")
            return None
        value = self.data[name]
        if not isinstance(value, Mapping):
            raise self.error(name, f"expected a table [{self.key(name)}], got {_type_name(value)}")
        return _Table(value, self.key(name), self.source)

    def pose(self, name: str) -> Pose:
        value = self.raw(name)
        return _check_pose(value, lambda reason: self.error(name, reason))


def _check_number(
    value: Any,
    fail: Any,
    *,
    minimum: Optional[float] = None,
    strict_minimum: bool = True,
    maximum: Optional[float] = None,
    strict_maximum: bool = True,
    what: str = "a number",
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise fail(f"expected {what}, got {_type_name(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise fail(f"expected {what} (finite), got {value!r}")
    too_small = minimum is not None and (number <= minimum if strict_minimum else number < minimum)
    too_large = maximum is not None and (number >= maximum if strict_maximum else number > maximum)
    if too_small or too_large:
        raise fail(f"expected {what}, got {value!r}")
    return number


def _check_pose(value: Any, fail: Any) -> Pose:
    what = "a pose [tx, ty, tz, tux, tuy, tuz] (metres, degrees): an array of 6 numbers"
    if not isinstance(value, (list, tuple)) or len(value) != 6:
        raise fail(f"expected {what}, got {_type_name(value)}")
    numbers = []
    for item in value:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise fail(f"expected {what}, got an element {_type_name(item)}")
        if not math.isfinite(float(item)):
            raise fail(f"expected {what}, got a non-finite element {item!r}")
        numbers.append(float(item))
    return (numbers[0], numbers[1], numbers[2], numbers[3], numbers[4], numbers[5])


def _parse_camera(top: _Table) -> Camera:
    table = top.table("camera")
    assert table is not None
    table.check_keys(_CAMERA_KEYS)
    fx = table.number("fx", minimum=0.0, what="a positive focal length (pixels)")
    fy = table.number("fy", minimum=0.0, what="a positive focal length (pixels)")
    cx = table.number("cx", what="a principal point coordinate (pixels)")
    cy = table.number("cy", what="a principal point coordinate (pixels)")
    width = table.integer("width", minimum=1, what="a positive integer width (pixels)")
    height = table.integer("height", minimum=1, what="a positive integer height (pixels)")
    # The intrinsics' rule is the core's (CameraIntrinsics): e.g. a subnormal focal
    # length passes "positive" here and is refused there. The core's message names
    # the parameter ("camera fx must ...").
    try:
        CameraIntrinsics(fx, fy, cx, cy)
    except CameraError as err:
        key = next((k for k in ("fx", "fy", "cx", "cy") if f"camera {k} " in str(err)), None)
        raise table.error(key, str(err)) from None
    return Camera(fx=fx, fy=fy, cx=cx, cy=cy, width=width, height=height)


def _parse_polygon(table: _Table) -> tuple[tuple[float, float], ...]:
    value = table.raw("points")
    what = "a closed polygon [[x, y], ...] of at least 3 vertices (metres)"
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        raise table.error("points", f"expected {what}, got {_type_name(value)}")
    vertices = []
    for index, vertex in enumerate(value):
        if (
            not isinstance(vertex, (list, tuple))
            or len(vertex) != 2
            or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in vertex)
            or not all(math.isfinite(float(c)) for c in vertex)
        ):
            raise table.error(
                "points", f"expected {what}; vertex {index} is {_type_name(vertex)}, not [x, y]"
            )
        vertices.append((float(vertex[0]), float(vertex[1])))
    return tuple(vertices)


def _parse_target(top: _Table) -> Target:
    table = top.table("target")
    assert table is not None
    table.check_keys(_TARGET_ALL)
    shape = table.choice("shape", SHAPES)
    allowed = _TARGET_COMMON + _TARGET_SHAPE_KEYS[shape]
    for name in table.data:
        if name not in allowed:
            users = [s for s, keys in _TARGET_SHAPE_KEYS.items() if name in keys]
            raise table.error(
                name,
                f"not used by shape '{shape}' (only by {', '.join(repr(u) for u in users)})",
            )
    n_points = table.integer("n_points", 100, minimum=8, what="an integer >= 8")
    size = table.number("size", 0.1, minimum=0.0, what="a positive size (metres)")
    seed = table.integer("seed", 0, minimum=0, what="a non-negative integer seed")
    petals = table.integer("petals", 5, minimum=2, what="an integer number of petals >= 2")
    amplitude = table.number(
        "amplitude",
        0.3,
        minimum=0.0,
        strict_minimum=False,
        maximum=1.0,
        what="an amplitude in [0, 1)",
    )
    inner = table.number("inner", 0.5, minimum=0.0, maximum=1.0, what="a ratio in (0, 1)")
    aspect = table.number(
        "aspect", 0.6, minimum=0.0, maximum=1.0, strict_maximum=False, what="a ratio in (0, 1]"
    )
    sample_offset = table.integer("sample_offset", 0, what="an integer number of samples")
    points = _parse_polygon(table) if shape == "points" else None
    target = Target(
        shape=shape,
        n_points=n_points,
        size=size,
        seed=seed,
        petals=petals,
        amplitude=amplitude,
        inner=inner,
        aspect=aspect,
        points=points,
        sample_offset=sample_offset,
    )
    # Build the contour once so that impossible shapes (a zero-area polygon, a blob
    # whose radius is not positive) are reported now, naming the key.
    from .targets import TargetError, make_target

    try:
        make_target(target)
    except TargetError as err:
        raise table.error(err.key, str(err)) from None
    return target


def _parse_dof(top: _Table) -> tuple[str, ...]:
    value = top.raw("dof", list(DOF_NAMES))
    what = f"a non-empty array of distinct names from {', '.join(DOF_NAMES)}"
    if not isinstance(value, (list, tuple)) or not value:
        raise top.error("dof", f"expected {what}, got {_type_name(value)}")
    for item in value:
        if not isinstance(item, str) or item not in DOF_NAMES:
            raise top.error("dof", f"expected {what}, got an element {_type_name(item)}")
    if len(set(value)) != len(value):
        raise top.error("dof", f"expected {what}, got duplicates")
    return tuple(name for name in DOF_NAMES if name in value)


def _parse_depth(top: _Table) -> Union[str, float]:
    value = top.raw("depth", "desired")
    what = "'desired', 'true' or a positive depth in metres"
    if isinstance(value, str):
        if value not in DEPTH_MODES:
            raise top.error("depth", f"expected {what}, got '{value}'")
        return value
    return _check_number(value, lambda r: top.error("depth", r), minimum=0.0, what=what)


def _parse_max_velocity(top: _Table) -> Optional[tuple[float, float]]:
    if not top.has("max_velocity"):
        return None
    value = top.raw("max_velocity")
    what = "a positive number (m/s and rad/s) or [linear m/s, angular rad/s], both positive"

    def fail(reason: str) -> ScenarioError:
        return top.error("max_velocity", reason)

    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise fail(f"expected {what}, got {_type_name(value)}")
        linear = _check_number(value[0], fail, minimum=0.0, what=what)
        angular = _check_number(value[1], fail, minimum=0.0, what=what)
        return (linear, angular)
    number = _check_number(value, fail, minimum=0.0, what=what)
    return (number, number)


def _parse_path(top: _Table, method: str) -> Optional[PathSpec]:
    table = top.table("path", required=False)
    if method != "path-following":
        if table is not None:
            raise top.error("path", "only allowed with method = 'path-following'")
        return None
    if table is None:
        raise top.error("path", "required with method = 'path-following' (give path.waypoints)")
    table.check_keys(_PATH_KEYS)
    value = table.raw("waypoints")
    if not isinstance(value, (list, tuple)) or not value:
        raise table.error(
            "waypoints",
            f"expected a non-empty array of cdMc poses [[tx, ty, tz, tux, tuy, tuz], ...], "
            f"got {_type_name(value)}",
        )
    waypoints = []
    for index, item in enumerate(value):
        waypoints.append(
            _check_pose(item, lambda r, i=index: table.error("waypoints", f"waypoint {i}: {r}"))
        )
    return PathSpec(
        waypoints=tuple(waypoints),
        reach_tolerance_m=table.number(
            "reach_tolerance_m", 0.005, minimum=0.0, what="a positive distance (metres)"
        ),
        reach_tolerance_deg=table.number(
            "reach_tolerance_deg", 1.0, minimum=0.0, what="a positive angle (degrees)"
        ),
        regularization=table.number(
            "regularization", 1e-8, minimum=0.0, what="a positive relative regularization"
        ),
        weight_bounds=_parse_weight_bounds(table),
    )


def _parse_weight_bounds(table: _Table) -> Optional[tuple[float, float]]:
    """``[path] weight_bounds = [lo, hi]``: finite numbers with ``lo <= 1 <= hi`` (or absent)."""
    if not table.has("weight_bounds"):
        return None
    value = table.raw("weight_bounds")
    what = "an array [lo, hi] of two finite numbers with lo <= 1 <= hi (w = 1 is Fourier IBVS)"
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise table.error("weight_bounds", f"expected {what}, got {_type_name(value)}")
    lo, hi = (_check_number(v, lambda r: table.error("weight_bounds", r), what=what) for v in value)
    if not lo <= 1.0 <= hi:
        raise table.error("weight_bounds", f"expected {what}, got [{lo!r}, {hi!r}]")
    return (lo, hi)


def _parse_image(top: _Table, features: str, pixel_sigma: float) -> Optional[ImageSpec]:
    """``[image]``: only with ``features = "image"`` (then the defaults if absent)."""
    table = top.table("image", required=False)
    if features != "image":
        if table is not None:
            raise top.error("image", "only allowed with features = 'image'")
        return None
    if table is None:
        return ImageSpec()
    table.check_keys(_IMAGE_KEYS)
    grey = "a grey level in [0, 255]"

    def non_negative(name: str, default: float, what: str) -> float:
        return table.number(name, default, minimum=0.0, strict_minimum=False, what=what)

    def grey_level(name: str, default: float) -> float:
        value = non_negative(name, default, grey)
        if value > 255.0:
            raise table.error(name, f"expected {grey}, got {value:g}")
        return value

    spec = ImageSpec(
        blur_sigma=non_negative("blur_sigma", 0.0, "a non-negative blur (pixels)"),
        noise=non_negative("noise", 0.0, "a non-negative noise (grey levels)"),
        supersample=table.integer("supersample", 8, minimum=1, what="an integer in 1..64"),
        foreground=grey_level("foreground", 50.0),
        background=grey_level("background", 200.0),
        smooth_sigma=non_negative("smooth_sigma", 0.0, "a non-negative smoothing (pixels)"),
        error=table.choice("error", IMAGE_ERRORS, "normal"),
    )
    if spec.supersample > 64:
        raise table.error("supersample", f"expected an integer in 1..64, got {spec.supersample}")
    if abs(spec.background - spec.foreground) < 20.0:
        raise table.error(
            "background",
            f"expected foreground and background at least 20 grey levels apart, got "
            f"{spec.foreground:g} and {spec.background:g}",
        )
    if spec.noise > 0.0 and pixel_sigma > 0.0:
        raise table.error(
            "noise", "give the image noise either here (grey levels) or as noise.pixel_sigma"
        )
    return spec


def _parse_adaptive_gain(top: _Table, method: str) -> Optional[tuple[float, float, float]]:
    """``[adaptive_gain]``: ``at_zero``, ``at_infinity``, ``slope_at_zero`` (all required)."""
    table = top.table("adaptive_gain", required=False)
    if table is None:
        return None
    if method not in ADAPTIVE_GAIN_METHODS:
        raise table.error(
            None,
            f"only allowed with method = {' | '.join(repr(m) for m in ADAPTIVE_GAIN_METHODS)} "
            f"(method is '{method}')",
        )
    if top.has("gain"):
        raise top.error(
            "gain",
            "give either 'gain' (constant) or [adaptive_gain], not both "
            "(adaptive_gain.at_infinity is the gain far from the goal)",
        )
    table.check_keys(_ADAPTIVE_GAIN_KEYS)
    return (
        table.number("at_zero", minimum=0.0, what="a positive gain at zero error (1/s)"),
        table.number("at_infinity", minimum=0.0, what="a positive gain for a large error (1/s)"),
        table.number(
            "slope_at_zero",
            minimum=0.0,
            what="a positive |d gain / d error| at zero error (1/s per normalized unit)",
        ),
    )


def scenario_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Validate a parsed scenario mapping (the TOML document as a dict).

    ``source`` names the origin in error messages and becomes ``Scenario.source``;
    when ``name`` is missing it defaults to the stem of ``source``.
    Raises :class:`ScenarioError` on the first problem found.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(source, None, f"expected a table of keys, got {_type_name(data)}")
    top = _Table(data, "", source)
    top.check_keys(_TOP_KEYS)
    for name in _TABLE_KEYS:
        if name in data and not isinstance(data[name], Mapping):
            raise top.error(name, f"expected a table [{name}], got {_type_name(data[name])}")

    default_name = Path(source).stem if source != "<dict>" else "scenario"
    name = top.raw("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise top.error("name", f"expected a non-empty string, got {_type_name(name)}")
    # The name becomes a folder of the output (out/<name>, a campaign's runs): it
    # must be one plain path component, so that no run writes outside its folder.
    if any(c in name for c in "/\\\0") or name.strip() in (".", "..") or len(name) > 200:
        raise top.error(
            "name",
            f"expected a plain name (no '/', '\\', NUL, not '.' or '..', at most 200 "
            f"characters: it names the output folder), got {name!r}",
        )
    method = top.choice("method", METHODS)
    for key, owners in METHOD_ONLY.items():
        if top.has(key) and method not in owners:
            allowed = " or ".join(f"'{o}'" for o in owners)
            raise top.error(key, f"only allowed with method = {allowed} (method is '{method}')")

    dof = _parse_dof(top)
    gain = top.number("gain", 0.5, minimum=0.0, what="a positive gain")
    dt = top.number("dt", 0.04, minimum=0.0, what="a positive time step (seconds)")
    max_iterations = top.integer("max_iterations", 2000, minimum=1, what="an integer >= 1")
    tolerance = top.number(
        "tolerance", 1e-5, minimum=0.0, what="a positive RMS error (normalized coordinates)"
    )
    # moments: the mean interaction by default (docs/baselines.md: it converged from
    # far more of the campaign's starts than L* or L).
    interaction = top.choice(
        "interaction", INTERACTIONS, "mean" if method == "moments" else "desired"
    )
    depth = _parse_depth(top)
    features = top.choice("features", FEATURES, "points")
    seed = top.integer("seed", 0, minimum=0, what="a non-negative integer seed")
    max_velocity = _parse_max_velocity(top)
    rotation_gain = (
        top.number("rotation_gain", minimum=0.0, what="a positive gain")
        if top.has("rotation_gain")
        else None
    )
    shift_method = top.choice("shift_method", SHIFT_METHODS, "affine")
    frequencies = (
        top.integer("frequencies", minimum=1, what="a positive number of frequencies")
        if top.has("frequencies")
        else None
    )

    camera = _parse_camera(top)
    target = _parse_target(top)
    if frequencies is not None and frequencies > target.n_points:
        raise top.error(
            "frequencies",
            f"expected at most target.n_points = {target.n_points}, got {frequencies}",
        )

    desired = top.table("desired")
    assert desired is not None
    desired.check_keys(("cMo",))
    desired_cMo = desired.pose("cMo")

    start = top.table("start")
    assert start is not None
    start.check_keys(("cMo", "cdMc"))
    if start.has("cMo") == start.has("cdMc"):
        got = "both" if start.has("cMo") else "neither"
        raise start.error(None, f"expected exactly one of start.cMo and start.cdMc, got {got}")
    start_cMo = start.pose("cMo") if start.has("cMo") else None
    start_cdMc = start.pose("cdMc") if start.has("cdMc") else None

    noise = top.table("noise", required=False)
    pixel_sigma = 0.0
    if noise is not None:
        noise.check_keys(("pixel_sigma",))
        pixel_sigma = noise.number(
            "pixel_sigma",
            0.0,
            minimum=0.0,
            strict_minimum=False,
            what="a non-negative standard deviation (pixels)",
        )

    path = _parse_path(top, method)
    image = _parse_image(top, features, pixel_sigma)
    adaptive_gain = _parse_adaptive_gain(top, method)
    pose_source = top.choice("pose_source", POSE_SOURCES, "contour")
    correspondence = top.choice("correspondence", CORRESPONDENCES, "estimated")
    if features == "image":
        # From pixels nothing but the image reaches the law (docs/images.md).
        if method not in IMAGE_METHODS:
            raise top.error(
                "method",
                f"method '{method}' needs the point correspondence, which an image does not "
                f"give; with features = 'image' use one of {', '.join(IMAGE_METHODS)}",
            )
        if correspondence == "true":
            raise top.error(
                "correspondence",
                "'true' needs features = 'points' (an image gives no correspondence)",
            )
        if method == "pbvs" and pose_source != "contour":
            raise top.error(
                "pose_source",
                f"'{pose_source}' uses the simulator's true pose or correspondence; with "
                "features = 'image' use 'contour'",
            )
        if depth == "true":
            raise top.error(
                "depth",
                "'true' reads the true current depths, which an image does not give; with "
                "features = 'image' use 'desired' or a number",
            )

    return Scenario(
        name=name,
        method=method,
        camera=camera,
        target=target,
        desired_cMo=desired_cMo,
        start_cMo=start_cMo,
        start_cdMc=start_cdMc,
        dof=dof,
        gain=gain,
        dt=dt,
        max_iterations=max_iterations,
        tolerance=tolerance,
        interaction=interaction,
        depth=depth,
        features=features,
        seed=seed,
        pixel_sigma=pixel_sigma,
        max_velocity=max_velocity,
        rotation_gain=rotation_gain,
        shift_method=shift_method,
        frequencies=frequencies,
        path=path,
        image=image,
        adaptive_gain=adaptive_gain,
        pose_source=pose_source,
        correspondence=correspondence,
        source=source,
    )


def read_scenario_dict(path: Union[str, Path]) -> dict[str, Any]:
    """The raw TOML mapping of a scenario file, not validated (for making variants).

    Raises :class:`ScenarioError` naming the file if it is missing, unreadable or
    not valid TOML.
    """
    source = str(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise ScenarioError(source, None, "no such file") from None
    except OSError as err:
        raise ScenarioError(source, None, f"cannot read the file: {err.strerror or err}") from None
    if _toml is None:  # pragma: no cover - depends on the interpreter
        raise ScenarioError(
            source, None, "reading TOML needs Python >= 3.11 or the 'tomli' package"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(source, None, "invalid TOML: the file is not UTF-8 text") from None
    try:
        return dict(_toml.loads(text))
    except _toml.TOMLDecodeError as err:
        raise ScenarioError(source, None, f"invalid TOML: {err}") from None


def load_scenario(path: Union[str, Path]) -> Scenario:
    """Read and validate a scenario TOML file.

    Raises :class:`ScenarioError` naming the file for a missing or unreadable file,
    invalid TOML, or any invalid key.
    """
    return scenario_from_dict(read_scenario_dict(path), source=str(path))


def with_method(scenario: Scenario, method: str, name: Optional[str] = None) -> Scenario:
    """The same run with another method (e.g. IBVS on a correspondence-free start).

    Method-specific options that the new method does not take (``path``,
    ``rotation_gain``, ``shift_method``, ``frequencies``, ``pose_source``, ``correspondence``,
    ``adaptive_gain``: then ``gain`` = its ``at_infinity``) are dropped; the name
    becomes ``name`` or ``"<old name>--<method>"``.  Raises :class:`ScenarioError`
    for an unknown method or ``path-following`` without a path.
    """
    if method not in METHODS:
        raise ScenarioError(scenario.source, "method", f"unknown method '{method}'")
    if method == "path-following" and scenario.path is None:
        raise ScenarioError(scenario.source, "path", "required with method = 'path-following'")
    adaptive = scenario.adaptive_gain if method in ADAPTIVE_GAIN_METHODS else None
    gain = scenario.gain
    if scenario.adaptive_gain is not None and adaptive is None:
        gain = scenario.adaptive_gain[1]
    return replace(
        scenario,
        method=method,
        gain=gain,
        adaptive_gain=adaptive,
        pose_source=scenario.pose_source if method == "pbvs" else "contour",
        correspondence=(
            scenario.correspondence if method in CORRESPONDENCE_METHODS else "estimated"
        ),
        name=name if name is not None else f"{scenario.name}--{method}",
        path=scenario.path if method == "path-following" else None,
        rotation_gain=scenario.rotation_gain if method == "straight-line" else None,
        shift_method=scenario.shift_method if method == "correspondence-free" else "affine",
        frequencies=scenario.frequencies if method == "fourier-ibvs" else None,
    )


# --------------------------------------------------------------------------------------------
# Built-in scenarios (the paper's experiments, shipped in fsvs/scenarios)
# --------------------------------------------------------------------------------------------

_BUILTIN_DIR = Path(__file__).resolve().parent / "scenarios"


def builtin_scenarios() -> list[str]:
    """Names (file stems) of the scenario files shipped with the package, sorted."""
    return sorted(p.stem for p in _BUILTIN_DIR.glob("*.toml"))


def builtin_scenario_path(name: str) -> Path:
    """Path of the built-in scenario ``name`` (with or without ``.toml``).

    Raises :class:`ScenarioError` listing the available names if there is none.
    """
    stem = name[:-5] if name.endswith(".toml") else name
    candidate = _BUILTIN_DIR / f"{stem}.toml"
    if stem in builtin_scenarios():
        return candidate
    available = ", ".join(builtin_scenarios()) or "none"
    raise ScenarioError(name, None, f"no built-in scenario of that name; available: {available}")
