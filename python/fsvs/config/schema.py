"""Reading TOML and checking it key by key: :class:`ScenarioError` and :class:`Table`.

Every problem raises :class:`ScenarioError`, a :class:`ValueError` whose message
names the file, the dotted key (``camera.fx``) and what was expected.  Scenario,
camera and campaign files share these checks.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

from .._fsvs import pose_to_matrix

try:
    import tomllib as _toml
except ModuleNotFoundError:  # Python < 3.11
    try:
        import tomli as _toml  # type: ignore[no-redef, import-not-found, unused-ignore]
    except ModuleNotFoundError:  # pragma: no cover - depends on the interpreter
        _toml = None  # type: ignore[assignment]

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


# --------------------------------------------------------------------------------------------
# Reading and validating
# --------------------------------------------------------------------------------------------

MISSING = object()


def type_name(value: Any) -> str:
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


class Table:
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

    def raw(self, name: str, default: Any = MISSING) -> Any:
        if name in self.data:
            return self.data[name]
        if default is MISSING:
            raise self.error(name, "missing required key")
        return default

    def number(
        self,
        name: str,
        default: Any = MISSING,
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
        return check_number(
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
        default: Any = MISSING,
        *,
        minimum: Optional[int] = None,
        maximum: Optional[int] = None,
        what: str = "an integer",
    ) -> int:
        value = self.raw(name, default)
        if name not in self.data:
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected {what}, got {type_name(value)}")
        if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
            raise self.error(name, f"expected {what}, got {value}")
        return int(value)

    def choice(self, name: str, choices: Sequence[str], default: Any = MISSING) -> str:
        value = self.raw(name, default)
        options = " | ".join(f"'{c}'" for c in choices)
        if not isinstance(value, str):
            raise self.error(name, f"expected one of {options}, got {type_name(value)}")
        if value not in choices:
            close = difflib.get_close_matches(value, choices, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise self.error(name, f"expected one of {options}, got '{value}'{hint}")
        return value

    def table(self, name: str, required: bool = True) -> Optional[Table]:
        if name not in self.data:
            if required:
                raise self.error(name, "missing required table")
            return None
        value = self.data[name]
        if not isinstance(value, Mapping):
            raise self.error(name, f"expected a table [{self.key(name)}], got {type_name(value)}")
        return Table(value, self.key(name), self.source)

    def pose(self, name: str) -> Pose:
        value = self.raw(name)
        return check_pose(value, lambda reason: self.error(name, reason))


def check_number(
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
        raise fail(f"expected {what}, got {type_name(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise fail(f"expected {what} (finite), got {value!r}")
    too_small = minimum is not None and (number <= minimum if strict_minimum else number < minimum)
    too_large = maximum is not None and (number >= maximum if strict_maximum else number > maximum)
    if too_small or too_large:
        raise fail(f"expected {what}, got {value!r}")
    return number


def check_pose(value: Any, fail: Any) -> Pose:
    what = "a pose [tx, ty, tz, tux, tuy, tuz] (metres, degrees): an array of 6 numbers"
    if not isinstance(value, (list, tuple)) or len(value) != 6:
        raise fail(f"expected {what}, got {type_name(value)}")
    numbers = []
    for item in value:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise fail(f"expected {what}, got an element {type_name(item)}")
        if not math.isfinite(float(item)):
            raise fail(f"expected {what}, got a non-finite element {item!r}")
        numbers.append(float(item))
    # the core's rule for a pose (e.g. |theta| <= 1e6 rad), named at this key
    try:
        pose_to_matrix(numbers)
    except ValueError as err:
        raise fail(str(err)) from None
    return (numbers[0], numbers[1], numbers[2], numbers[3], numbers[4], numbers[5])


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
    except IsADirectoryError:
        raise ScenarioError(source, None, "is a directory, not a file") from None
    except OSError as err:
        raise ScenarioError(source, None, f"cannot read the file: {err.strerror or err}") from None
    if _toml is None:  # pragma: no cover - depends on the interpreter
        raise ScenarioError(
            source, None, "reading TOML needs Python >= 3.11 or the 'tomli' package"
        )
    try:
        # utf-8-sig: a UTF-8 byte order mark (some Windows editors write one) is not TOML
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ScenarioError(source, None, "invalid TOML: the file is not UTF-8 text") from None
    try:
        return dict(_toml.loads(text))
    except _toml.TOMLDecodeError as err:
        raise ScenarioError(source, None, f"invalid TOML: {err}") from None
