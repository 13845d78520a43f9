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

import math
from dataclasses import fields, replace
from pathlib import Path
from typing import Any, Mapping, Optional, Union

from .._fsvs import CameraError, CameraIntrinsics
from .limits import (
    MAX_ITERATIONS,
    MAX_TARGET_POINTS,
    MAX_TRAJECTORY_POINTS,
    MIN_CONTOUR_POINTS,
)
from .methods import (
    ADAPTIVE_GAIN_METHODS,
    CORRESPONDENCES,
    DEPTH_MODES,
    DOF_NAMES,
    FEATURES,
    IMAGE_ERRORS,
    IMAGE_METHODS,
    INTERACTIONS,
    METHOD_ONLY,
    METHODS,
    POSE_SOURCES,
    SHAPES,
    SHIFT_METHODS,
    TARGET_ALL,
    TARGET_COMMON,
    TARGET_SHAPE_KEYS,
)
from .model import Camera, ImageSpec, PathSpec, Scenario, Target
from .robot import parse_robot
from .schema import (
    ScenarioError,
    Table,
    check_number,
    check_pose,
    read_scenario_dict,
    type_name,
)

SCENARIO_KEYS = (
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
    "robot",
)
_TABLE_KEYS = SCENARIO_KEYS[SCENARIO_KEYS.index("camera") :]
_ADAPTIVE_GAIN_KEYS = ("at_zero", "at_infinity", "slope_at_zero")
_CAMERA_KEYS = ("fx", "fy", "cx", "cy", "width", "height")
_PATH_KEYS = (
    "waypoints",
    "reach_tolerance_m",
    "reach_tolerance_deg",
    "regularization",
    "weight_bounds",
)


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


def parse_camera(top: Table) -> Camera:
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


def _parse_polygon(table: Table) -> tuple[tuple[float, float], ...]:
    value = table.raw("points")
    what = "a closed polygon [[x, y], ...] of at least 3 vertices (metres)"
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        raise table.error("points", f"expected {what}, got {type_name(value)}")
    vertices = []
    for index, vertex in enumerate(value):
        if (
            not isinstance(vertex, (list, tuple))
            or len(vertex) != 2
            or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in vertex)
            or not all(math.isfinite(float(c)) for c in vertex)
        ):
            raise table.error(
                "points", f"expected {what}; vertex {index} is {type_name(vertex)}, not [x, y]"
            )
        vertices.append((float(vertex[0]), float(vertex[1])))
    return tuple(vertices)


def _parse_target(top: Table) -> Target:
    table = top.table("target")
    assert table is not None
    table.check_keys(TARGET_ALL)
    shape = table.choice("shape", SHAPES)
    allowed = TARGET_COMMON + TARGET_SHAPE_KEYS[shape]
    for name in table.data:
        if name not in allowed:
            users = [s for s, keys in TARGET_SHAPE_KEYS.items() if name in keys]
            raise table.error(
                name,
                f"not used by shape '{shape}' (only by {', '.join(repr(u) for u in users)})",
            )
    n_points = table.integer(
        "n_points",
        100,
        minimum=MIN_CONTOUR_POINTS,
        maximum=MAX_TARGET_POINTS,
        what=f"an integer >= {MIN_CONTOUR_POINTS} (at most {MAX_TARGET_POINTS})",
    )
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


def _parse_dof(top: Table) -> tuple[str, ...]:
    value = top.raw("dof", list(DOF_NAMES))
    what = f"a non-empty array of distinct names from {', '.join(DOF_NAMES)}"
    if not isinstance(value, (list, tuple)) or not value:
        raise top.error("dof", f"expected {what}, got {type_name(value)}")
    for item in value:
        if not isinstance(item, str) or item not in DOF_NAMES:
            raise top.error("dof", f"expected {what}, got an element {type_name(item)}")
    if len(set(value)) != len(value):
        raise top.error("dof", f"expected {what}, got duplicates")
    return tuple(name for name in DOF_NAMES if name in value)


def _parse_depth(top: Table) -> Union[str, float]:
    value = top.raw("depth", "desired")
    what = "'desired', 'true' or a positive depth in metres"
    if isinstance(value, str):
        if value not in DEPTH_MODES:
            raise top.error("depth", f"expected {what}, got '{value}'")
        return value
    return check_number(value, lambda r: top.error("depth", r), minimum=0.0, what=what)


def _parse_max_velocity(top: Table) -> Optional[tuple[float, float]]:
    if not top.has("max_velocity"):
        return None
    value = top.raw("max_velocity")
    what = "a positive number (m/s and rad/s) or [linear m/s, angular rad/s], both positive"

    def fail(reason: str) -> ScenarioError:
        return top.error("max_velocity", reason)

    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise fail(f"expected {what}, got {type_name(value)}")
        linear = check_number(value[0], fail, minimum=0.0, what=what)
        angular = check_number(value[1], fail, minimum=0.0, what=what)
        return (linear, angular)
    number = check_number(value, fail, minimum=0.0, what=what)
    return (number, number)


def _parse_path(top: Table, method: str) -> Optional[PathSpec]:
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
            f"got {type_name(value)}",
        )
    waypoints = []
    for index, item in enumerate(value):
        waypoints.append(
            check_pose(item, lambda r, i=index: table.error("waypoints", f"waypoint {i}: {r}"))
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


def _parse_weight_bounds(table: Table) -> Optional[tuple[float, float]]:
    """``[path] weight_bounds = [lo, hi]``: finite numbers with ``lo <= 1 <= hi`` (or absent)."""
    if not table.has("weight_bounds"):
        return None
    value = table.raw("weight_bounds")
    what = "an array [lo, hi] of two finite numbers with lo <= 1 <= hi (w = 1 is Fourier IBVS)"
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise table.error("weight_bounds", f"expected {what}, got {type_name(value)}")
    lo, hi = (check_number(v, lambda r: table.error("weight_bounds", r), what=what) for v in value)
    if not lo <= 1.0 <= hi:
        raise table.error("weight_bounds", f"expected {what}, got [{lo!r}, {hi!r}]")
    return (lo, hi)


def _parse_image(top: Table, features: str, pixel_sigma: float) -> Optional[ImageSpec]:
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


def _parse_adaptive_gain(top: Table, method: str) -> Optional[tuple[float, float, float]]:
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
        raise ScenarioError(source, None, f"expected a table of keys, got {type_name(data)}")
    top = Table(data, "", source)
    top.check_keys(SCENARIO_KEYS)
    for name in _TABLE_KEYS:
        if name in data and not isinstance(data[name], Mapping):
            raise top.error(name, f"expected a table [{name}], got {type_name(data[name])}")

    default_name = Path(source).stem if source != "<dict>" else "scenario"
    name = top.raw("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise top.error("name", f"expected a non-empty string, got {type_name(name)}")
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
    max_iterations = top.integer(
        "max_iterations",
        2000,
        minimum=1,
        maximum=MAX_ITERATIONS,
        what=f"an integer >= 1 (at most {MAX_ITERATIONS})",
    )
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

    camera = parse_camera(top)
    target = _parse_target(top)
    if target.n_points * (max_iterations + 1) > MAX_TRAJECTORY_POINTS:
        raise top.error(
            "max_iterations",
            f"the trajectory would hold target.n_points x (max_iterations + 1) = "
            f"{target.n_points * (max_iterations + 1)} image points, at most "
            f"{MAX_TRAJECTORY_POINTS} (about 2 GB): lower max_iterations or target.n_points",
        )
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
        robot=parse_robot(top),
        source=source,
    )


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
    # the keys of other methods (METHOD_ONLY, as for campaign runs) back to their defaults
    defaults: dict[str, Any] = {f.name: f.default for f in fields(Scenario)}
    dropped = {key: defaults[key] for key, owners in METHOD_ONLY.items() if method not in owners}
    return replace(
        scenario,
        method=method,
        gain=gain,
        adaptive_gain=adaptive,
        name=name if name is not None else f"{scenario.name}--{method}",
        path=scenario.path if method == "path-following" else None,
        **dropped,
    )


# --------------------------------------------------------------------------------------------
# Built-in scenarios (the paper's experiments, shipped in fsvs/scenarios)
# --------------------------------------------------------------------------------------------

_BUILTIN_DIR = Path(__file__).resolve().parent.parent / "scenarios"


def builtin_scenarios() -> list[str]:
    """Names (file stems) of the scenario files shipped with the package, sorted."""
    return sorted(p.stem for p in _BUILTIN_DIR.glob("*.toml"))


def builtin_on_arm(name: str) -> bool:
    """Whether the built-in scenario ``name`` runs on an arm (``[robot]``: the robot extra)."""
    return load_scenario(builtin_scenario_path(name)).robot is not None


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
