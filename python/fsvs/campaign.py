"""Convergence campaigns: many random starts of one base scenario, several methods.

A campaign file (TOML, ``docs/campaign.md``) names a base scenario, a list of
methods, a number of trials, a seed and the distributions of the start pose, the
target shape and the pixel noise.  :func:`sample_starts` draws one start per
trial (deterministic: trial ``i`` uses ``numpy.random.default_rng([seed, i])``),
:func:`run_campaign` runs every method from every start (in-process, in a
process pool, or on a ``dask.distributed`` cluster: the same rows whatever the
backend) and :meth:`CampaignResult.write` writes the per-run table, the
per-method summary (CSV and Markdown) and two success-rate plots.

Start geometry, in the target frame (the target lies in its plane z = 0 and is
seen from the side of -z): the camera centre is at ``distance`` from the look-at
point (the target frame origin, moved by ``offset`` in the target plane), on the
ray whose angle to the target normal is ``tilt`` (azimuth uniform in [0, 360°));
its optical axis passes through the look-at point; its orientation is the
smallest rotation of the desired-like orientation (camera axes = target axes)
that turns the optical axis onto that ray, followed by a rotation by ``inplane``
about the optical axis.  The start is given to the simulator as
``start.cdMc = matrix_to_pose(cdMo @ inv(cMo))`` with the base scenario's desired
pose ``cdMo``.

Units: metres, degrees (pose vectors theta-u in degrees), pixels for the noise.
"""

from __future__ import annotations

import concurrent.futures
import copy
import csv
import difflib
import math
import os
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import scenario as _scenario
from ._fsvs import matrix_to_pose, pose_to_matrix, so3_exp
from .scenario import (
    SHAPES,
    ScenarioError,
    _Table,
    _type_name,
    builtin_scenario_path,
    builtin_scenarios,
    read_scenario_dict,
    scenario_from_dict,
)
from .simulator import _progress_bar

__all__ = [
    "METHOD_VARIANTS",
    "SUMMARY_COLUMNS",
    "TRIAL_COLUMNS",
    "Campaign",
    "CampaignResult",
    "Start",
    "builtin_campaign_path",
    "builtin_campaigns",
    "campaign_from_dict",
    "load_campaign",
    "plot_success_rate",
    "read_trials",
    "run_campaign",
    "sample_start",
    "sample_starts",
    "split_method",
    "start_matrix",
    "trial_scenario_dict",
    "wilson_interval",
]

Array = npt.NDArray[np.float64]
Range = tuple[float, float]
Pose = tuple[float, float, float, float, float, float]

#: Columns of ``trials.csv`` / :attr:`CampaignResult.trials`, in order.
TRIAL_COLUMNS = (
    "trial",
    "method",
    "tilt_deg",
    "azimuth_deg",
    "inplane_deg",
    "distance_m",
    "offset_m",
    "shape",
    "target_seed",
    "pixel_sigma",
    "seed",
    "status",
    "iterations",
    "final_translation_error_m",
    "final_rotation_error_deg",
    "final_feature_rms",
    "max_line_deviation_m",
    "path_length_m",
    "message",
)

#: Columns of ``summary.csv`` / :meth:`CampaignResult.summary`, in order.  The iteration,
#: error, line-deviation and path-length statistics are over the converged runs only.
SUMMARY_COLUMNS = (
    "method",
    "runs",
    "converged",
    "success_rate",
    "success_ci_low",
    "success_ci_high",
    "median_iterations",
    "p95_iterations",
    "median_final_translation_error_m",
    "p95_final_translation_error_m",
    "median_final_rotation_error_deg",
    "median_max_line_deviation_m",
    "median_path_length_m",
    "target_lost_rate",
    "diverged_rate",
    "max_iterations_rate",
    "error_rate",
)

_TOP_KEYS = (
    "name",
    "description",
    "base",
    "methods",
    "trials",
    "seed",
    "start",
    "target",
    "noise",
    "override",
)
_START_KEYS = ("tilt_deg", "inplane_deg", "distance_m", "offset_m")
_TARGET_SPECIAL = ("shapes", "random_blob_seed")
#: Scenario target keys that the campaign's [target] table may set for every run.
_TARGET_OVERRIDABLE = tuple(k for k in _scenario._TARGET_ALL if k != "shape")
#: Top-level scenario keys that [override] may not set (the campaign sets them).
_NOT_OVERRIDABLE = {
    "name": "the run names are '<campaign>-<trial>-<method>'",
    "method": "give the methods as 'methods'",
    "seed": "the noise seed is drawn per trial (see docs/campaign.md)",
    "start": "the start is drawn from [start]",
    "target": "set target keys in the campaign's [target] table",
    "noise": "give the noise as [noise] pixel_sigma",
    "desired": "the desired pose is the base scenario's",
    "path": "path following is not a campaign method",
}
#: Methods that cannot run in a campaign (they need more than a start).
_NOT_CAMPAIGN_METHODS = {"path-following": "it needs waypoints relative to a fixed start"}
#: Method variants a campaign can list beside the methods, ``<method>:<variant>``: the
#: method with the scenario key that reads the simulator's truth, for comparison with
#: the default (correspondence-free) form from the same starts.
METHOD_VARIANTS: dict[str, tuple[str, str, str]] = {
    "straight-line:true": ("straight-line", "correspondence", "true"),
    "pbvs:simulator": ("pbvs", "pose_source", "simulator"),
    "pbvs:homography": ("pbvs", "pose_source", "homography"),
}


def split_method(label: str) -> tuple[str, dict[str, str]]:
    """A campaign's method label as (scenario method, scenario keys of its variant)."""
    if label in METHOD_VARIANTS:
        method, key, value = METHOD_VARIANTS[label]
        return method, {key: value}
    return label, {}


_STATUSES = ("converged", "max_iterations", "target_lost", "diverged", "error")
#: Candidate blob seeds tried per trial with random_blob_seed (a seed whose radius is
#: not positive everywhere is skipped).
_BLOB_SEED_TRIES = 100

_BUILTIN_DIR = Path(__file__).resolve().parent / "scenarios" / "campaigns"


# --------------------------------------------------------------------------------------------
# The campaign
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Campaign:
    """A validated campaign file (see ``docs/campaign.md``).

    Ranges are ``(lo, hi)`` with ``lo <= hi`` (uniform draws; ``lo == hi`` is a
    constant).  ``base_data`` is the raw base scenario mapping with the
    campaign's ``[override]`` and ``[target]`` keys applied (not the start, shape,
    seed or noise, which are drawn per trial); ``base_path`` its file.
    ``incompatible`` lists ``(method, shape)`` pairs that the scenario
    validation rejects: their runs are recorded with status ``error``.
    """

    name: str
    source: str
    base: str
    base_path: str
    base_data: dict[str, Any]
    methods: tuple[str, ...]
    trials: int
    seed: int
    tilt_deg: Range
    inplane_deg: Range
    distance_m: Range
    offset_m: Range
    shapes: tuple[str, ...]
    pixel_sigma: Range
    random_blob_seed: bool = False
    description: str = ""
    override: dict[str, Any] = field(default_factory=dict)
    incompatible: tuple[tuple[str, str, str], ...] = ()

    def with_trials(self, trials: int) -> Campaign:
        """The same campaign with another number of trials (the first trials are the same)."""
        if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
            raise ScenarioError(self.source, "trials", f"expected an integer >= 1, got {trials!r}")
        return replace(self, trials=trials)


@dataclass(frozen=True)
class Start:
    """One trial's draw: the start pose and the per-trial parameters.

    ``cdMc`` is the start camera in the desired camera frame (pose vector, metres
    and degrees); ``seed`` the scenario's noise seed; ``target_seed`` the blob seed
    drawn with ``random_blob_seed`` (``None``: the base scenario's).
    """

    trial: int
    tilt_deg: float
    azimuth_deg: float
    inplane_deg: float
    distance_m: float
    offset_m: float
    offset_direction_deg: float
    shape: str
    pixel_sigma: float
    seed: int
    target_seed: Optional[int]
    cdMc: Pose


def _check_range(
    table: _Table,
    name: str,
    default: Any,
    *,
    minimum: Optional[float] = None,
    maximum: Optional[float] = None,
    strict_maximum: bool = False,
    what: str,
) -> Range:
    """A ``[lo, hi]`` range (or one number, a constant) with ``minimum <= lo <= hi <= maximum``."""
    value = table.raw(name, default)
    full = f"[lo, hi] with lo <= hi, or one number, {what}"
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise table.error(name, f"expected {full}; got {_type_name(value)}")
        items = list(value)
    else:
        items = [value, value]
    numbers = []
    for item in items:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise table.error(name, f"expected {full}; got an element {_type_name(item)}")
        if not math.isfinite(float(item)):
            raise table.error(name, f"expected {full}; got a non-finite element {item!r}")
        numbers.append(float(item))
    lo, hi = numbers
    if lo > hi:
        raise table.error(name, f"expected {full}; got lo {lo:g} > hi {hi:g}")
    too_large = maximum is not None and (hi >= maximum if strict_maximum else hi > maximum)
    if (minimum is not None and lo < minimum) or too_large:
        raise table.error(name, f"expected {full}; got [{lo:g}, {hi:g}]")
    return (lo, hi)


def _resolve_base(top: _Table, source: str) -> Path:
    value = top.raw("base")
    if not isinstance(value, str) or not value.strip():
        raise top.error(
            "base", f"expected a built-in scenario name or a path, got {_type_name(value)}"
        )
    folder = Path(source).parent if source != "<dict>" else Path(".")
    candidate = folder / value
    if candidate.is_file():
        return candidate
    stem = value[:-5] if value.endswith(".toml") else value
    if stem in builtin_scenarios():
        return builtin_scenario_path(stem)
    close = difflib.get_close_matches(stem, builtin_scenarios(), n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    raise top.error(
        "base",
        f"no file {candidate} and no built-in scenario '{value}'{hint}; built-in: "
        f"{', '.join(builtin_scenarios())}",
    )


def _parse_methods(top: _Table) -> tuple[str, ...]:
    value = top.raw("methods")
    known = tuple(m for m in _scenario.METHODS if m not in _NOT_CAMPAIGN_METHODS)
    known += tuple(METHOD_VARIANTS)
    what = f"a non-empty array of distinct method names from {', '.join(known)}"
    if not isinstance(value, (list, tuple)) or not value:
        raise top.error("methods", f"expected {what}, got {_type_name(value)}")
    for item in value:
        if not isinstance(item, str):
            raise top.error("methods", f"expected {what}, got an element {_type_name(item)}")
        if item in _NOT_CAMPAIGN_METHODS:
            raise top.error(
                "methods", f"'{item}' cannot run in a campaign: {_NOT_CAMPAIGN_METHODS[item]}"
            )
        if item not in known:
            close = difflib.get_close_matches(item, known, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise top.error("methods", f"unknown method '{item}'{hint}; expected {what}")
    if len(set(value)) != len(value):
        raise top.error("methods", f"expected {what}, got duplicates")
    return tuple(value)


def _parse_shapes(table: Optional[_Table], base_shape: str) -> tuple[str, ...]:
    if table is None or not table.has("shapes"):
        return (base_shape,)
    value = table.raw("shapes")
    what = f"a non-empty array of distinct shapes from {', '.join(SHAPES)}"
    if not isinstance(value, (list, tuple)) or not value:
        raise table.error("shapes", f"expected {what}, got {_type_name(value)}")
    for item in value:
        if not isinstance(item, str) or item not in SHAPES:
            close = (
                difflib.get_close_matches(str(item), SHAPES, n=1) if isinstance(item, str) else []
            )
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise table.error("shapes", f"expected {what}, got an element {_type_name(item)}{hint}")
    if len(set(value)) != len(value):
        raise table.error("shapes", f"expected {what}, got duplicates")
    return tuple(value)


def _shape_target(base_target: Mapping[str, Any], shape: str) -> dict[str, Any]:
    """The base target table for another shape: keys that shape does not take are dropped."""
    allowed = set(_scenario._TARGET_COMMON) | set(_scenario._TARGET_SHAPE_KEYS.get(shape, ()))
    target = {k: copy.deepcopy(v) for k, v in base_target.items() if k in allowed}
    target["shape"] = shape
    return target


def _method_data(data: Mapping[str, Any], label: str) -> dict[str, Any]:
    """``data`` with the method of ``label`` (a method or a :data:`METHOD_VARIANTS` entry)
    set, the method-specific keys of other methods dropped and the variant's key set."""
    method, variant = split_method(label)
    out = {k: copy.deepcopy(v) for k, v in data.items()}
    out["method"] = method
    for key, owners in _scenario.METHOD_ONLY.items():
        if method not in owners:
            out.pop(key, None)
    out.update(variant)
    out.pop("path", None)
    if method not in _scenario.ADAPTIVE_GAIN_METHODS:
        schedule = out.pop("adaptive_gain", None)
        if isinstance(schedule, Mapping) and "at_infinity" in schedule and "gain" not in out:
            # the constant gain of a method without a schedule: the gain far from the goal
            out["gain"] = schedule["at_infinity"]
    return out


def _assemble(
    base_data: Mapping[str, Any],
    method: str,
    shape: str,
    cdMc: Sequence[float],
    seed: int,
    pixel_sigma: float,
    target_seed: Optional[int],
    name: str,
) -> dict[str, Any]:
    data = _method_data(base_data, method)
    data["name"] = name
    data["seed"] = int(seed)
    data["target"] = _shape_target(base_data.get("target", {}), shape)
    if target_seed is not None:
        data["target"]["seed"] = int(target_seed)
    data["start"] = {"cdMc": [float(v) for v in cdMc]}
    noise = dict(base_data.get("noise", {})) if isinstance(base_data.get("noise"), Mapping) else {}
    noise["pixel_sigma"] = float(pixel_sigma)
    data["noise"] = noise
    return data


def campaign_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Campaign:
    """Validate a parsed campaign mapping (the TOML document as a dict).

    Everything that can be checked before a run is checked here: the campaign's
    keys, the base scenario (errors name the base file), the methods, and the base
    scenario with the overrides for every shape.  Raises :class:`ScenarioError`
    naming ``source`` (or the base file) and the dotted key.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(source, None, f"expected a table of keys, got {_type_name(data)}")
    top = _Table(data, "", source)
    top.check_keys(_TOP_KEYS)
    default_name = Path(source).stem if source != "<dict>" else "campaign"
    name = top.raw("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise top.error("name", f"expected a non-empty string, got {_type_name(name)}")
    description = top.raw("description", "")
    if not isinstance(description, str):
        raise top.error("description", f"expected a string, got {_type_name(description)}")
    methods = _parse_methods(top)
    trials = top.integer("trials", minimum=1, what="an integer >= 1")
    seed = top.integer("seed", 0, minimum=0, what="a non-negative integer seed")

    base_path = _resolve_base(top, source)
    raw_base = read_scenario_dict(base_path)
    base = scenario_from_dict(raw_base, source=str(base_path))  # errors name the base file

    start = top.table("start")
    assert start is not None
    start.check_keys(_START_KEYS)
    tilt = _check_range(
        start,
        "tilt_deg",
        _scenario._MISSING,
        minimum=0.0,
        maximum=90.0,
        strict_maximum=True,
        what="out-of-plane tilt angles in [0, 90) degrees",
    )
    inplane = _check_range(
        start,
        "inplane_deg",
        _scenario._MISSING,
        minimum=-360.0,
        maximum=360.0,
        what="rotations about the optical axis in [-360, 360] degrees",
    )
    distance = _check_range(
        start, "distance_m", _scenario._MISSING, what="positive distances (metres)"
    )
    if distance[0] <= 0.0:
        raise start.error("distance_m", f"expected positive distances (metres), got {distance}")
    offset = _check_range(
        start, "offset_m", 0.0, minimum=0.0, what="non-negative lateral offsets (metres)"
    )

    target = top.table("target", required=False)
    if target is not None:
        target.check_keys(_TARGET_SPECIAL + _TARGET_OVERRIDABLE)
    shapes = _parse_shapes(target, base.target.shape)
    random_blob_seed = False
    target_overrides: dict[str, Any] = {}
    if target is not None:
        value = target.raw("random_blob_seed", False)
        if not isinstance(value, bool):
            raise target.error(
                "random_blob_seed", f"expected true or false, got {_type_name(value)}"
            )
        random_blob_seed = value
        if random_blob_seed and "blob" not in shapes:
            raise target.error("random_blob_seed", "only used with 'blob' in target.shapes")
        if random_blob_seed and target.has("seed"):
            raise target.error("seed", "give either target.seed or random_blob_seed = true")
        for key in _TARGET_OVERRIDABLE:
            if not target.has(key):
                continue
            users = [s for s in shapes if key in _scenario._TARGET_COMMON]
            users += [s for s in shapes if key in _scenario._TARGET_SHAPE_KEYS.get(s, ())]
            if not users:
                raise target.error(key, f"not used by any of the shapes {', '.join(shapes)}")
            target_overrides[key] = copy.deepcopy(target.data[key])

    noise = top.table("noise", required=False)
    if noise is not None:
        noise.check_keys(("pixel_sigma",))
        pixel_sigma = _check_range(
            noise,
            "pixel_sigma",
            _scenario._MISSING,
            minimum=0.0,
            what="non-negative standard deviations (pixels)",
        )
    else:
        pixel_sigma = (base.pixel_sigma, base.pixel_sigma)

    override_table = top.table("override", required=False)
    override: dict[str, Any] = {}
    if override_table is not None:
        allowed = tuple(k for k in _scenario._TOP_KEYS if k not in _NOT_OVERRIDABLE)
        for key in override_table.data:
            if key in _NOT_OVERRIDABLE:
                raise override_table.error(
                    str(key), f"cannot be overridden: {_NOT_OVERRIDABLE[key]}"
                )
        override_table.check_keys(allowed)
        used = {split_method(m)[0] for m in methods}
        for key, owners in _scenario.METHOD_ONLY.items():
            if key in override_table.data and not used.intersection(owners):
                names = " or ".join(f"'{o}'" for o in owners)
                raise override_table.error(
                    key, f"only used by method {names}, which is not in methods"
                )
        override = copy.deepcopy(dict(override_table.data))

    base_data: dict[str, Any] = copy.deepcopy(dict(raw_base))
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(base_data.get(key), Mapping):
            merged = dict(base_data[key])
            merged.update(value)
            base_data[key] = merged
        else:
            base_data[key] = value
    base_target = dict(base_data.get("target", {}))
    base_target.update(target_overrides)
    base_data["target"] = base_target

    incompatible = _validate_runs(
        base_data,
        methods,
        shapes,
        pixel_sigma[1],
        source=source,
        base_source=str(base_path),
        override=override,
        target_overrides=target_overrides,
        base_shape=base.target.shape,
    )
    return Campaign(
        name=name,
        source=source,
        base=str(top.raw("base")),
        base_path=str(base_path),
        base_data=base_data,
        methods=methods,
        trials=trials,
        seed=seed,
        tilt_deg=tilt,
        inplane_deg=inplane,
        distance_m=distance,
        offset_m=offset,
        shapes=shapes,
        pixel_sigma=pixel_sigma,
        random_blob_seed=random_blob_seed,
        description=description,
        override=override,
        incompatible=incompatible,
    )


def _validate_runs(
    base_data: Mapping[str, Any],
    methods: Sequence[str],
    shapes: Sequence[str],
    pixel_sigma: float,
    *,
    source: str,
    base_source: str,
    override: Mapping[str, Any],
    target_overrides: Mapping[str, Any],
    base_shape: str,
) -> tuple[tuple[str, str, str], ...]:
    """Validate the run scenario of every (method, shape) before any run.

    A problem with a key that the campaign sets (``[override]``, ``[target]``) or one
    that ``correspondence-free`` has too (the shape itself) is a campaign error; a method that only
    rejects some shape is returned as ``(method, shape, message)`` and its runs
    are recorded with status ``error``.
    """

    def check(method: str, shape: str) -> Optional[ScenarioError]:
        data = _assemble(
            base_data, method, shape, (0.0,) * 6, 0, pixel_sigma, None, f"check-{method}"
        )
        try:
            scenario_from_dict(data, source=base_source)
        except ScenarioError as err:
            return err
        return None

    def campaign_error(err: ScenarioError, shape: str) -> Optional[ScenarioError]:
        key = err.key or ""
        head, _, rest = key.partition(".")
        if head == "method" and "features" in override:
            # a method that cannot run from images, with [override] features = "image"
            return ScenarioError(source, "methods", err.reason)
        if head in override:
            return ScenarioError(source, f"override.{key}", err.reason)
        if head == "target" and rest in target_overrides:
            return ScenarioError(source, key, err.reason)
        if head == "noise":
            return ScenarioError(source, "noise.pixel_sigma", err.reason)
        return None

    incompatible: list[tuple[str, str, str]] = []
    for shape in shapes:
        # the reference: a method that runs from points and from images
        reference = check("correspondence-free", shape)
        if reference is not None:
            mapped = campaign_error(reference, shape)
            if mapped is not None:
                raise mapped
            if shape != base_shape:
                raise ScenarioError(
                    source,
                    "target.shapes",
                    f"shape '{shape}' with the base scenario's target: {reference.key}: "
                    f"{reference.reason}",
                )
            raise reference
        for method in methods:
            err = check(method, shape)
            if err is None:
                continue
            mapped = campaign_error(err, shape)
            if mapped is not None:
                raise mapped
            incompatible.append((method, shape, str(err)))
    return tuple(incompatible)


def builtin_campaigns() -> list[str]:
    """Names (file stems) of the campaign files shipped with the package, sorted."""
    return sorted(p.stem for p in _BUILTIN_DIR.glob("*.toml"))


def builtin_campaign_path(name: str) -> Path:
    """Path of the built-in campaign ``name`` (with or without ``.toml``)."""
    stem = name[:-5] if name.endswith(".toml") else name
    if stem in builtin_campaigns():
        return _BUILTIN_DIR / f"{stem}.toml"
    available = ", ".join(builtin_campaigns()) or "none"
    raise ScenarioError(name, None, f"no built-in campaign of that name; available: {available}")


def load_campaign(path: Union[str, Path]) -> Campaign:
    """Read and validate a campaign file, or a built-in campaign by name.

    ``path`` is a file if one exists there; otherwise a built-in campaign name
    (:func:`builtin_campaigns`).  Raises :class:`ScenarioError` naming the file and
    the key.
    """
    candidate = Path(path)
    if not candidate.is_file():
        stem = candidate.name[:-5] if candidate.name.endswith(".toml") else candidate.name
        if str(path) in (stem, f"{stem}.toml") and stem in builtin_campaigns():
            candidate = builtin_campaign_path(stem)
        elif not candidate.exists():
            available = ", ".join(builtin_campaigns()) or "none"
            raise ScenarioError(
                str(path), None, f"no such file (nor a built-in campaign: {available})"
            )
    data = read_scenario_dict(candidate)
    return campaign_from_dict(data, source=str(candidate))


# --------------------------------------------------------------------------------------------
# Starts
# --------------------------------------------------------------------------------------------


def start_matrix(
    tilt_deg: float,
    azimuth_deg: float,
    inplane_deg: float,
    distance_m: float,
    offset_m: float = 0.0,
    offset_direction_deg: float = 0.0,
) -> Array:
    """``oMc``: the start camera in the target frame (4x4), see the module docstring.

    The camera centre is ``L + distance * n`` with the look-at point
    ``L = offset * (cos b, sin b, 0)`` and ``n = (sin t cos a, sin t sin a, -cos t)``
    (t tilt, a azimuth, b offset direction); the optical axis is ``-n``; the
    orientation is ``R_u(t) @ R_z(inplane)`` with ``u = (sin a, -cos a, 0)``, the
    smallest rotation taking the target z axis onto ``-n``.
    """
    t = math.radians(tilt_deg)
    a = math.radians(azimuth_deg)
    b = math.radians(offset_direction_deg)
    n = np.array([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), -math.cos(t)])
    look_at = offset_m * np.array([math.cos(b), math.sin(b), 0.0])
    tilt_rotation = so3_exp(t * np.array([math.sin(a), -math.cos(a), 0.0]))
    spin = so3_exp(np.array([0.0, 0.0, math.radians(inplane_deg)]))
    oMc = np.eye(4)
    oMc[:3, :3] = tilt_rotation @ spin
    oMc[:3, 3] = look_at + distance_m * n
    return oMc


def _uniform(rng: np.random.Generator, bounds: Range) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _blob_seed(rng: np.random.Generator, base_target: Mapping[str, Any]) -> int:
    """A blob seed whose contour can be built (radius positive everywhere)."""
    from .targets import TargetError, make_target

    target = _shape_target(base_target, "blob")
    size = float(target.get("size", 0.1))
    n_points = int(target.get("n_points", 100))
    seed = 0
    for _ in range(_BLOB_SEED_TRIES):
        seed = int(rng.integers(0, 2**31))
        try:
            make_target(_scenario.Target(shape="blob", n_points=n_points, size=size, seed=seed))
        except TargetError:
            continue
        return seed
    return seed  # pragma: no cover - recorded as an error run


def sample_start(campaign: Campaign, trial: int) -> Start:
    """Trial ``trial``'s start, from ``numpy.random.default_rng([campaign.seed, trial])``.

    Draw order (every draw is made, whatever the ranges): tilt, azimuth, in-plane
    angle, distance, offset, offset direction, shape, pixel sigma, noise seed,
    then the blob seed (only with ``random_blob_seed`` and a blob).
    """
    rng = np.random.default_rng([campaign.seed, trial])
    tilt = _uniform(rng, campaign.tilt_deg)
    azimuth = float(rng.uniform(0.0, 360.0))
    inplane = _uniform(rng, campaign.inplane_deg)
    distance = _uniform(rng, campaign.distance_m)
    offset = _uniform(rng, campaign.offset_m)
    direction = float(rng.uniform(0.0, 360.0))
    shape = campaign.shapes[int(rng.integers(0, len(campaign.shapes)))]
    sigma = _uniform(rng, campaign.pixel_sigma)
    seed = int(rng.integers(0, 2**31))
    target_seed = None
    if campaign.random_blob_seed and shape == "blob":
        target_seed = _blob_seed(rng, campaign.base_data.get("target", {}))
    oMc = start_matrix(tilt, azimuth, inplane, distance, offset, direction)
    cdMo = pose_to_matrix(np.array(campaign.base_data["desired"]["cMo"], dtype=np.float64))
    cdMc = np.asarray(matrix_to_pose(cdMo @ oMc), dtype=np.float64)
    pose = (
        float(cdMc[0]),
        float(cdMc[1]),
        float(cdMc[2]),
        float(cdMc[3]),
        float(cdMc[4]),
        float(cdMc[5]),
    )
    return Start(
        trial=trial,
        tilt_deg=tilt,
        azimuth_deg=azimuth,
        inplane_deg=inplane,
        distance_m=distance,
        offset_m=offset,
        offset_direction_deg=direction,
        shape=shape,
        pixel_sigma=sigma,
        seed=seed,
        target_seed=target_seed,
        cdMc=pose,
    )


def sample_starts(campaign: Campaign) -> list[Start]:
    """The starts of trials ``0 .. trials - 1`` (deterministic, see :func:`sample_start`)."""
    return [sample_start(campaign, i) for i in range(campaign.trials)]


def trial_scenario_dict(campaign: Campaign, start: Start, method: str) -> dict[str, Any]:
    """The scenario mapping of one run (validate with :func:`fsvs.scenario.scenario_from_dict`).

    The base scenario with the overrides, ``method``, the drawn shape (target keys
    that shape does not take dropped), the start as ``start.cdMc``, the trial's
    noise seed and pixel sigma, and the name ``<campaign>-<trial>-<method>``.
    """
    return _assemble(
        campaign.base_data,
        method,
        start.shape,
        start.cdMc,
        start.seed,
        start.pixel_sigma,
        start.target_seed,
        f"{campaign.name}-{start.trial:05d}-{method.replace(':', '-')}",
    )


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------

#: One run: (row index, trial row prefix, run source, scenario mapping).
_Job = tuple[int, dict[str, Any], str, dict[str, Any]]


def _run_job(job: _Job) -> tuple[int, dict[str, Any], float]:
    """Run one (trial, method); never raises for a run's own failure (status ``error``)."""
    from .simulator import simulate

    index, prefix, source, data = job
    row = dict(prefix)
    started = time.perf_counter()
    try:
        result = simulate(scenario_from_dict(data, source=source))
    except ScenarioError as err:
        row.update(_error_fields(str(err)))
    except Exception as err:  # a bug in a method must not end a long campaign
        row.update(_error_fields(f"{type(err).__name__}: {err}"))
    else:
        row.update(
            status=result.status,
            iterations=int(result.iterations),
            final_translation_error_m=float(result.final_translation_error_m),
            final_rotation_error_deg=float(result.final_rotation_error_deg),
            final_feature_rms=float(result.final_feature_rms),
            max_line_deviation_m=float(result.max_line_deviation_m),
            path_length_m=float(result.path_length_m),
            message=result.stop_reason,
        )
    return index, row, time.perf_counter() - started


def _error_fields(message: str) -> dict[str, Any]:
    return {
        "status": "error",
        "iterations": 0,
        "final_translation_error_m": math.nan,
        "final_rotation_error_deg": math.nan,
        "final_feature_rms": math.nan,
        "max_line_deviation_m": math.nan,
        "path_length_m": math.nan,
        "message": message,
    }


def _run_chunk(jobs: list[_Job]) -> list[tuple[int, dict[str, Any], float]]:
    return [_run_job(job) for job in jobs]


def _jobs(campaign: Campaign, starts: Sequence[Start]) -> list[_Job]:
    jobs: list[_Job] = []
    for start in starts:
        for method in campaign.methods:
            prefix = {
                "trial": start.trial,
                "method": method,
                "tilt_deg": start.tilt_deg,
                "azimuth_deg": start.azimuth_deg,
                "inplane_deg": start.inplane_deg,
                "distance_m": start.distance_m,
                "offset_m": start.offset_m,
                "shape": start.shape,
                "target_seed": start.target_seed,
                "pixel_sigma": start.pixel_sigma,
                "seed": start.seed,
            }
            source = f"{campaign.source} (trial {start.trial}, {method})"
            data = trial_scenario_dict(campaign, start, method)
            jobs.append((len(jobs), prefix, source, data))
    return jobs


def _chunks(jobs: list[_Job], workers: int) -> list[list[_Job]]:
    size = max(1, min(16, len(jobs) // (4 * max(workers, 1))))
    return [jobs[i : i + size] for i in range(0, len(jobs), size)]


@dataclass
class CampaignResult:
    """The rows of a campaign run: one per (trial, method), in trial then method order.

    ``trials`` holds the :data:`TRIAL_COLUMNS` of every run (deterministic: the
    same campaign gives the same rows on every backend).  ``run_seconds`` is the
    wall time of each run (same order; not deterministic, kept out of the tables),
    ``elapsed_s`` the campaign's wall time, ``backend`` ``"serial"``,
    ``"processes"`` or ``"dask"`` and ``workers`` the number of worker processes
    (0 for dask).
    """

    campaign: Campaign
    starts: list[Start]
    trials: list[dict[str, Any]]
    run_seconds: list[float] = field(default_factory=list)
    elapsed_s: float = 0.0
    backend: str = "serial"
    workers: int = 1

    def column(self, name: str, method: Optional[str] = None) -> npt.NDArray[Any]:
        """One column of :attr:`trials` as an array (only ``method``'s rows if given)."""
        rows = [r for r in self.trials if method is None or r["method"] == method]
        return np.array([r[name] for r in rows])

    def summary(self) -> list[dict[str, Any]]:
        """One row per method (:data:`SUMMARY_COLUMNS`), in the campaign's method order.

        ``success_rate`` and the ``*_rate`` columns are fractions of the method's runs
        (status ``converged``, ``target_lost``, ``diverged``, ``max_iterations``,
        ``error``).  Medians and 95th percentiles (``numpy.percentile``, linear) of
        the iterations, final errors, line deviation and path length are over the
        converged runs only (NaN when none converged).
        """
        rows = []
        for method in self.campaign.methods:
            runs = [r for r in self.trials if r["method"] == method]
            ok = [r for r in runs if r["status"] == "converged"]
            count = len(runs)

            def rate(status: str, runs: list[dict[str, Any]] = runs, count: int = count) -> float:
                hits = sum(1 for r in runs if r["status"] == status)
                return hits / count if count else math.nan

            def stat(key: str, q: float, ok: list[dict[str, Any]] = ok) -> float:
                if not ok:
                    return math.nan
                values = np.array([float(r[key]) for r in ok], dtype=np.float64)
                return float(np.percentile(values, q))

            rows.append(
                {
                    "method": method,
                    "runs": count,
                    "converged": len(ok),
                    "success_rate": rate("converged"),
                    "success_ci_low": wilson_interval(len(ok), count)[0],
                    "success_ci_high": wilson_interval(len(ok), count)[1],
                    "median_iterations": stat("iterations", 50.0),
                    "p95_iterations": stat("iterations", 95.0),
                    "median_final_translation_error_m": stat("final_translation_error_m", 50.0),
                    "p95_final_translation_error_m": stat("final_translation_error_m", 95.0),
                    "median_final_rotation_error_deg": stat("final_rotation_error_deg", 50.0),
                    "median_max_line_deviation_m": stat("max_line_deviation_m", 50.0),
                    "median_path_length_m": stat("path_length_m", 50.0),
                    "target_lost_rate": rate("target_lost"),
                    "diverged_rate": rate("diverged"),
                    "max_iterations_rate": rate("max_iterations"),
                    "error_rate": rate("error"),
                }
            )
        return rows

    def markdown(self) -> str:
        """The summary as a Markdown document (``summary.md``)."""
        c = self.campaign

        def span(bounds: Range, unit: str) -> str:
            lo, hi = bounds
            return f"{lo:g} {unit}" if lo == hi else f"{lo:g} to {hi:g} {unit}"

        lines = [
            f"# Campaign {c.name}",
            "",
        ]
        if c.description:
            lines += [c.description, ""]
        lines += [
            f"{c.trials} trials, seed {c.seed}, base scenario `{c.base}`; every method ran "
            f"from the same {c.trials} starts.",
            "",
            f"- out-of-plane tilt: {span(c.tilt_deg, 'deg')} (azimuth 0 to 360 deg)",
            f"- in-plane angle: {span(c.inplane_deg, 'deg')}",
            f"- distance to the target centre: {span(c.distance_m, 'm')}",
            f"- lateral offset of the look-at point: {span(c.offset_m, 'm')}",
            f"- shapes: {', '.join(c.shapes)}"
            + (" (a random blob seed per trial)" if c.random_blob_seed else ""),
            f"- pixel noise sigma: {span(c.pixel_sigma, 'px')}",
            "",
            "Success = status `converged`. Iterations, final errors, line deviation and "
            "path length are over the **converged runs** of each method (p95: 95th "
            "percentile); the last columns are fractions of all runs.",
            "",
            "| method | runs | success | 95 % interval | iterations median | iterations p95 | "
            "final translation error median (m) | final translation error p95 (m) | "
            "final rotation error median (deg) | line deviation median (m) | "
            "path length median (m) | target lost | diverged | max iterations | error |",
            "|---|" + "---:|" * 14,
        ]
        for row in self.summary():
            cells = [
                row["method"],
                str(row["runs"]),
                _percent(row["success_rate"]),
                f"{_percent(row['success_ci_low'])}–{_percent(row['success_ci_high'])}",
                _fmt(row["median_iterations"], "{:.0f}"),
                _fmt(row["p95_iterations"], "{:.0f}"),
                _fmt(row["median_final_translation_error_m"], "{:.2e}"),
                _fmt(row["p95_final_translation_error_m"], "{:.2e}"),
                _fmt(row["median_final_rotation_error_deg"], "{:.2e}"),
                _fmt(row["median_max_line_deviation_m"], "{:.4f}"),
                _fmt(row["median_path_length_m"], "{:.4f}"),
                _percent(row["target_lost_rate"]),
                _percent(row["diverged_rate"]),
                _percent(row["max_iterations_rate"]),
                _percent(row["error_rate"]),
            ]
            lines.append("| " + " | ".join(cells) + " |")
        errors = [r for r in self.trials if r["status"] == "error"]
        if errors:
            lines += ["", "## Errors", ""]
            seen: list[tuple[str, str]] = []
            for r in errors:
                message = str(r["message"]).split(": ", 1)[-1]
                if (r["method"], message) not in seen:
                    seen.append((r["method"], message))
            for method, message in seen[:20]:
                lines.append(f"- {method}: {message}")
        lines += [
            "",
            "Plots: [success-vs-tilt.png](success-vs-tilt.png), "
            "[success-vs-inplane.png](success-vs-inplane.png); every run: "
            "[trials.csv](trials.csv).",
        ]
        return "\n".join(lines) + "\n"

    def write(self, out_dir: Union[str, Path], plots: bool = True) -> list[Path]:
        """Write ``trials.csv``, ``summary.csv``, ``summary.md`` and (with ``plots``)
        ``success-vs-tilt.png`` and ``success-vs-inplane.png`` into ``out_dir``."""
        directory = Path(out_dir)
        directory.mkdir(parents=True, exist_ok=True)
        written = [
            _write_csv(directory / "trials.csv", TRIAL_COLUMNS, self.trials),
            _write_csv(directory / "summary.csv", SUMMARY_COLUMNS, self.summary()),
        ]
        markdown = directory / "summary.md"
        markdown.write_text(self.markdown(), encoding="utf-8")
        written.append(markdown)
        if plots:
            written.append(plot_success_rate(self, "tilt_deg", directory / "success-vs-tilt.png"))
            written.append(
                plot_success_rate(self, "inplane_deg", directory / "success-vs-inplane.png")
            )
        return written


#: How each ``trials.csv`` column is read back (:func:`read_trials`); others are strings.
_INT_COLUMNS = ("trial", "seed", "iterations")
_FLOAT_COLUMNS = (
    "tilt_deg",
    "azimuth_deg",
    "inplane_deg",
    "distance_m",
    "offset_m",
    "pixel_sigma",
    "final_translation_error_m",
    "final_rotation_error_deg",
    "final_feature_rms",
    "max_line_deviation_m",
    "path_length_m",
)


def read_trials(campaign: Campaign, path: Union[str, Path]) -> CampaignResult:
    """The :class:`CampaignResult` of a ``trials.csv`` written by ``campaign`` (to redo its
    tables and plots without running it again); empty cells become NaN / None."""
    rows: list[dict[str, Any]] = []
    with open(path, newline="", encoding="utf-8") as handle:
        for raw in csv.DictReader(handle):
            row: dict[str, Any] = {}
            for key in TRIAL_COLUMNS:
                value = raw.get(key, "")
                if key in _INT_COLUMNS:
                    row[key] = int(value) if value not in ("", None) else -1
                elif key in _FLOAT_COLUMNS:
                    row[key] = float(value) if value not in ("", None) else math.nan
                elif key == "target_seed":
                    row[key] = int(value) if value not in ("", None) else None
                else:
                    row[key] = value
            rows.append(row)
    return CampaignResult(campaign=campaign, starts=sample_starts(campaign), trials=rows)


def _fmt(value: float, pattern: str) -> str:
    return "–" if not math.isfinite(value) else pattern.format(value)


def _percent(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{100.0 * value:.1f} %"


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)  # shortest round-trip text: the CSV is bit-exact
    return str(value)


def _write_csv(path: Path, columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> Path:
    with path.open("w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c)) for c in columns])
    return path


def run_campaign(
    campaign: Campaign,
    workers: Optional[int] = None,
    client: Optional[Any] = None,
    progress: bool = False,
) -> CampaignResult:
    """Run every method from every start of ``campaign``.

    Backends: ``client`` (a ``dask.distributed.Client``): ``client.map`` over
    chunks of runs and ``client.gather``; otherwise ``workers`` processes
    (:class:`concurrent.futures.ProcessPoolExecutor`, default ``os.cpu_count()``);
    ``workers = 1`` runs in this process.  The rows are the same on every backend
    (each run depends only on its trial's start and seed) and come back in trial
    then method order.  A run that raises (a :class:`ScenarioError`, e.g. a method
    that cannot handle the drawn shape, or any other exception) is recorded with
    status ``error`` and the message.  ``progress`` shows a tqdm bar over the runs
    if tqdm is installed.
    """
    if client is not None and workers is not None:
        raise ValueError("give either workers (process pool) or client (dask), not both")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    started = time.perf_counter()
    starts = sample_starts(campaign)
    jobs = _jobs(campaign, starts)
    bar = _progress_bar(len(jobs), campaign.name, unit="run", leave=True) if progress else None
    outputs: list[Optional[tuple[dict[str, Any], float]]] = [None] * len(jobs)

    def collect(chunk_result: list[tuple[int, dict[str, Any], float]]) -> None:
        for index, row, seconds in chunk_result:
            outputs[index] = (row, seconds)
        if bar is not None:
            bar.update(len(chunk_result))

    try:
        if client is not None:
            backend, count = "dask", 0
            _run_dask(client, _chunks(jobs, 8), collect)
        else:
            count = int(workers) if workers is not None else (os.cpu_count() or 1)
            count = max(1, min(count, len(jobs)))
            if count == 1:
                backend = "serial"
                for job in jobs:
                    collect([_run_job(job)])
            else:
                backend = "processes"
                with concurrent.futures.ProcessPoolExecutor(max_workers=count) as pool:
                    futures = [pool.submit(_run_chunk, chunk) for chunk in _chunks(jobs, count)]
                    try:
                        for future in concurrent.futures.as_completed(futures):
                            collect(future.result())
                    except BaseException:
                        for future in futures:
                            future.cancel()
                        raise
    finally:
        if bar is not None:
            bar.close()
    rows: list[dict[str, Any]] = []
    seconds: list[float] = []
    for output in outputs:
        assert output is not None
        rows.append({c: output[0].get(c) for c in TRIAL_COLUMNS})
        seconds.append(output[1])
    return CampaignResult(
        campaign=campaign,
        starts=starts,
        trials=rows,
        run_seconds=seconds,
        elapsed_s=time.perf_counter() - started,
        backend=backend,
        workers=count,
    )


def _run_dask(
    client: Any,
    chunks: list[list[_Job]],
    collect: Callable[[list[tuple[int, dict[str, Any], float]]], None],
) -> None:
    futures = client.map(_run_chunk, chunks, pure=False)
    try:
        from distributed import as_completed
    except ImportError:  # pragma: no cover - a client without distributed installed
        for result in client.gather(futures):
            collect(result)
        return
    for future in as_completed(futures):  # type: ignore[no-untyped-call, unused-ignore]
        collect(future.result())


# --------------------------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------------------------

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
_PLOT_LABELS = {
    "tilt_deg": ("out-of-plane tilt (deg)", "Success rate against the out-of-plane tilt"),
    "inplane_deg": ("in-plane angle (deg)", "Success rate against the in-plane angle"),
}


#: Trials per bin of the success-rate plots, and the fewest bins: a campaign with fewer
#: than MIN_BINS x TRIALS_PER_BIN trials gets MIN_BINS bins of fewer trials (their
#: confidence intervals show it).
TRIALS_PER_BIN = 25
MIN_BINS = 4
MAX_BINS = 12


def wilson_interval(successes: int, runs: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % for the default ``z``):
    ``(low, high)`` fractions; ``(nan, nan)`` without runs."""
    if runs <= 0:
        return (math.nan, math.nan)
    p = successes / runs
    denominator = 1.0 + z * z / runs
    centre = (p + z * z / (2 * runs)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / runs + z * z / (4 * runs * runs)) / denominator
    if successes == 0:
        return (0.0, min(1.0, centre + half))
    if successes == runs:
        return (max(0.0, centre - half), 1.0)
    return (max(0.0, centre - half), min(1.0, centre + half))


def _bin_edges(result: CampaignResult, variable: str, bins: Optional[int]) -> Array:
    bounds = result.campaign.tilt_deg if variable == "tilt_deg" else result.campaign.inplane_deg
    if variable not in _PLOT_LABELS:
        values = result.column(variable).astype(np.float64)
        bounds = (float(np.min(values)), float(np.max(values)))
    count = (
        bins
        if bins is not None
        else min(MAX_BINS, max(MIN_BINS, result.campaign.trials // TRIALS_PER_BIN))
    )
    if bounds[0] == bounds[1]:
        return np.array([bounds[0] - 0.5, bounds[1] + 0.5])
    return np.linspace(bounds[0], bounds[1], count + 1)


_LINESTYLES = ("--", "-", "-.", ":", "-")


def plot_success_rate(
    result: CampaignResult,
    variable: str,
    path: Union[str, Path],
    bins: Optional[int] = None,
) -> Path:
    """Binned success rate (%) of every method against ``variable`` (a trial column in
    degrees, ``"tilt_deg"`` or ``"inplane_deg"``), one line with markers per method.

    ``bins`` equal-width bins over the campaign's range (default one per
    :data:`TRIALS_PER_BIN` trials, at least :data:`MIN_BINS`, at most :data:`MAX_BINS`);
    a bin without runs is left out.  Error bars: the 95 % Wilson interval of each bin's
    rate (:func:`wilson_interval`).  Written as a PNG to ``path``.
    """
    from .plots import _new_figure, _save

    edges = _bin_edges(result, variable, bins)
    centres = 0.5 * (edges[:-1] + edges[1:])
    figure = _new_figure(6.4, 4.2)
    ax = figure.add_subplot(1, 1, 1)
    for i, method in enumerate(result.campaign.methods):
        values = result.column(variable, method).astype(np.float64)
        success = result.column("status", method) == "converged"
        index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, len(centres) - 1)
        rates = np.full(len(centres), np.nan)
        low = np.full(len(centres), np.nan)
        high = np.full(len(centres), np.nan)
        for b in range(len(centres)):
            members = index == b
            if np.any(members):
                rates[b] = 100.0 * float(np.mean(success[members]))
                lo, hi = wilson_interval(int(np.sum(success[members])), int(np.sum(members)))
                low[b], high[b] = 100.0 * lo, 100.0 * hi
        # Methods can coincide (IBVS and correspondence-free from the same starts):
        # the earlier lines are drawn wider, dashed and with larger hollow markers so
        # that a line hidden under a later one still shows.
        n_methods = len(result.campaign.methods)
        # the methods' bars side by side within a bin, so that they do not hide each other
        spread = 0.25 * (edges[1] - edges[0]) if len(edges) > 1 else 0.0
        dx = spread * ((i - (n_methods - 1) / 2) / max(n_methods - 1, 1))
        ax.errorbar(
            centres + dx,
            rates,
            yerr=np.vstack([rates - low, high - rates]),
            fmt="none",
            ecolor=f"C{i % 10}",
            elinewidth=0.8,
            capsize=2.0,
            alpha=0.7,
            zorder=1 + i,
        )
        ax.plot(
            centres + dx,
            rates,
            color=f"C{i % 10}",
            marker=_MARKERS[i % len(_MARKERS)],
            linestyle=_LINESTYLES[i % len(_LINESTYLES)],
            linewidth=1.2 + 1.2 * (n_methods - 1 - i) / max(n_methods - 1, 1),
            markersize=5 + 4 * (n_methods - 1 - i) / max(n_methods - 1, 1),
            markerfacecolor="none" if i < n_methods - 1 else None,
            label=method,
            zorder=2 + i,
        )
    xlabel, title = _PLOT_LABELS.get(variable, (variable, f"Success rate against {variable}"))
    ax.set_xlabel(xlabel)
    ax.set_ylabel("success rate (%, converged runs)")
    ax.set_ylim(-5.0, 105.0)
    ax.set_xlim(float(edges[0]), float(edges[-1]))
    c = result.campaign
    ax.set_title(
        f"{title}\n{c.name}: {c.trials} trials, {len(centres)} bins, 95 % Wilson intervals",
        fontsize="medium",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    figure.tight_layout()
    return _save(figure, Path(path))
