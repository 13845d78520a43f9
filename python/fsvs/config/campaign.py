"""Campaign files (TOML, ``docs/campaign.md``): strict parsing and validation.

A campaign names a base scenario, a list of methods, a number of trials, a seed and
the distributions of the start pose, the target shape and the pixel noise.
:func:`load_campaign` reads a file, :func:`campaign_from_dict` validates a parsed
mapping (the base scenario with the overrides is validated for every method and
shape before a run); errors are :class:`fsvs.config.ScenarioError`.  Units: metres,
degrees, pixels for the noise.
"""

from __future__ import annotations

import copy
import difflib
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

from .methods import (
    ADAPTIVE_GAIN_METHODS,
    METHOD_ONLY,
    METHODS,
    SHAPES,
    TARGET_ALL,
    TARGET_COMMON,
    TARGET_SHAPE_KEYS,
)
from .scenario import SCENARIO_KEYS, builtin_scenario_path, builtin_scenarios, scenario_from_dict
from .schema import MISSING, ScenarioError, Table, read_scenario_dict, type_name

Range = tuple[float, float]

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
_TARGET_OVERRIDABLE = tuple(k for k in TARGET_ALL if k != "shape")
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


_BUILTIN_DIR = Path(__file__).resolve().parent.parent / "scenarios" / "campaigns"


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


def _check_range(
    table: Table,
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
            raise table.error(name, f"expected {full}; got {type_name(value)}")
        items = list(value)
    else:
        items = [value, value]
    numbers = []
    for item in items:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise table.error(name, f"expected {full}; got an element {type_name(item)}")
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


def _resolve_base(top: Table, source: str) -> Path:
    value = top.raw("base")
    if not isinstance(value, str) or not value.strip():
        raise top.error(
            "base", f"expected a built-in scenario name or a path, got {type_name(value)}"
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


def _parse_methods(top: Table) -> tuple[str, ...]:
    value = top.raw("methods")
    known = tuple(m for m in METHODS if m not in _NOT_CAMPAIGN_METHODS)
    known += tuple(METHOD_VARIANTS)
    what = f"a non-empty array of distinct method names from {', '.join(known)}"
    if not isinstance(value, (list, tuple)) or not value:
        raise top.error("methods", f"expected {what}, got {type_name(value)}")
    for item in value:
        if not isinstance(item, str):
            raise top.error("methods", f"expected {what}, got an element {type_name(item)}")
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


def _parse_shapes(table: Optional[Table], base_shape: str) -> tuple[str, ...]:
    if table is None or not table.has("shapes"):
        return (base_shape,)
    value = table.raw("shapes")
    what = f"a non-empty array of distinct shapes from {', '.join(SHAPES)}"
    if not isinstance(value, (list, tuple)) or not value:
        raise table.error("shapes", f"expected {what}, got {type_name(value)}")
    for item in value:
        if not isinstance(item, str) or item not in SHAPES:
            close = (
                difflib.get_close_matches(str(item), SHAPES, n=1) if isinstance(item, str) else []
            )
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise table.error("shapes", f"expected {what}, got an element {type_name(item)}{hint}")
    if len(set(value)) != len(value):
        raise table.error("shapes", f"expected {what}, got duplicates")
    return tuple(value)


def shape_target(base_target: Mapping[str, Any], shape: str) -> dict[str, Any]:
    """The base target table for another shape: keys that shape does not take are dropped."""
    allowed = set(TARGET_COMMON) | set(TARGET_SHAPE_KEYS.get(shape, ()))
    target = {k: copy.deepcopy(v) for k, v in base_target.items() if k in allowed}
    target["shape"] = shape
    return target


def _method_data(data: Mapping[str, Any], label: str) -> dict[str, Any]:
    """``data`` with the method of ``label`` (a method or a :data:`METHOD_VARIANTS` entry)
    set, the method-specific keys of other methods dropped and the variant's key set."""
    method, variant = split_method(label)
    out = {k: copy.deepcopy(v) for k, v in data.items()}
    out["method"] = method
    for key, owners in METHOD_ONLY.items():
        if method not in owners:
            out.pop(key, None)
    out.update(variant)
    out.pop("path", None)
    if method not in ADAPTIVE_GAIN_METHODS:
        schedule = out.pop("adaptive_gain", None)
        if isinstance(schedule, Mapping) and "at_infinity" in schedule and "gain" not in out:
            # the constant gain of a method without a schedule: the gain far from the goal
            out["gain"] = schedule["at_infinity"]
    return out


def assemble_run(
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
    data["target"] = shape_target(base_data.get("target", {}), shape)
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
        raise ScenarioError(source, None, f"expected a table of keys, got {type_name(data)}")
    top = Table(data, "", source)
    top.check_keys(_TOP_KEYS)
    default_name = Path(source).stem if source != "<dict>" else "campaign"
    name = top.raw("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise top.error("name", f"expected a non-empty string, got {type_name(name)}")
    description = top.raw("description", "")
    if not isinstance(description, str):
        raise top.error("description", f"expected a string, got {type_name(description)}")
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
        MISSING,
        minimum=0.0,
        maximum=90.0,
        strict_maximum=True,
        what="out-of-plane tilt angles in [0, 90) degrees",
    )
    inplane = _check_range(
        start,
        "inplane_deg",
        MISSING,
        minimum=-360.0,
        maximum=360.0,
        what="rotations about the optical axis in [-360, 360] degrees",
    )
    distance = _check_range(start, "distance_m", MISSING, what="positive distances (metres)")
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
                "random_blob_seed", f"expected true or false, got {type_name(value)}"
            )
        random_blob_seed = value
        if random_blob_seed and "blob" not in shapes:
            raise target.error("random_blob_seed", "only used with 'blob' in target.shapes")
        if random_blob_seed and target.has("seed"):
            raise target.error("seed", "give either target.seed or random_blob_seed = true")
        for key in _TARGET_OVERRIDABLE:
            if not target.has(key):
                continue
            users = [s for s in shapes if key in TARGET_COMMON]
            users += [s for s in shapes if key in TARGET_SHAPE_KEYS.get(s, ())]
            if not users:
                raise target.error(key, f"not used by any of the shapes {', '.join(shapes)}")
            target_overrides[key] = copy.deepcopy(target.data[key])

    noise = top.table("noise", required=False)
    if noise is not None:
        noise.check_keys(("pixel_sigma",))
        pixel_sigma = _check_range(
            noise,
            "pixel_sigma",
            MISSING,
            minimum=0.0,
            what="non-negative standard deviations (pixels)",
        )
    else:
        pixel_sigma = (base.pixel_sigma, base.pixel_sigma)

    override_table = top.table("override", required=False)
    override: dict[str, Any] = {}
    if override_table is not None:
        allowed = tuple(k for k in SCENARIO_KEYS if k not in _NOT_OVERRIDABLE)
        for key in override_table.data:
            if key in _NOT_OVERRIDABLE:
                raise override_table.error(
                    str(key), f"cannot be overridden: {_NOT_OVERRIDABLE[key]}"
                )
        override_table.check_keys(allowed)
        used = {split_method(m)[0] for m in methods}
        for key, owners in METHOD_ONLY.items():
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
        data = assemble_run(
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
