"""Print the Markdown table of bad inputs in docs/reliability.md.

The rows are the tables of ``tests/test_errors.py`` (``BAD_INPUTS``: must raise the
documented error; ``WRONG_TYPES``: a TypeError naming the argument; ``KNOWN_BUGS``:
still open, run as strict xfails;
``EXTREME_VELOCITY_CALLS``: extreme but valid inputs, a finite velocity or an
error). Every call is made here against the installed ``fsvs`` and the table shows
what it raises now, so the page stays true to the build.

Run from the repository root:

    .venv/bin/python docs/scripts/bad_inputs.py                  # print the table
    .venv/bin/python docs/scripts/bad_inputs.py --write docs/reliability.md

``--write`` replaces the text between the ``<!-- bad-inputs:begin -->`` and
``<!-- bad-inputs:end -->`` markers of the file.
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import re
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BEGIN = "<!-- bad-inputs:begin -->"
END = "<!-- bad-inputs:end -->"


def _load_table() -> ModuleType:
    sys.path.insert(0, str(ROOT / "tests"))
    spec = importlib.util.spec_from_file_location("test_errors", ROOT / "tests" / "test_errors.py")
    if spec is None or spec.loader is None:
        raise SystemExit("cannot load tests/test_errors.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _names(module: ModuleType) -> dict[int, str]:
    """id -> name of the module's named test inputs (D, C, NAN_PTS, T_SHEAR, ...)."""
    out = {}
    for name, value in vars(module).items():
        if name.isupper() and isinstance(value, (np.ndarray, list)) and name != "BAD_INPUTS":
            out[id(value)] = name
    return out


def _arg(value: Any, names: dict[int, str]) -> str:
    if id(value) in names:
        return names[id(value)]
    if isinstance(value, np.ndarray):
        notes = []
        if value.dtype.kind in "fc" and value.size:
            if np.isnan(value).any():
                notes.append("NaN")
            if np.isinf(value).any():
                notes.append("inf")
            finite = value[np.isfinite(value)]
            if finite.size and np.abs(finite).max() >= 1e100:
                notes.append(f"max {np.abs(finite).max():.0e}")
            if finite.size and 0 < np.abs(finite[finite != 0]).min(initial=1.0) < 1e-300:
                notes.append("subnormal")
        shape = "×".join(str(s) for s in value.shape) or "0-d"
        kind = {"f": "", "c": " complex", "b": " bool", "i": " int"}.get(value.dtype.kind, "")
        return f"array {shape}{kind}" + (f" ({', '.join(notes)})" if notes else "")
    if isinstance(value, float):
        return repr(value) if abs(value) < 1e6 or value != value else f"{value:.0e}"
    if isinstance(value, int) and abs(value) > 1e6:
        exp = len(str(abs(value))) - 1
        return f"{value}" if exp < 7 else f"~1e{exp}"
    if isinstance(value, (list, tuple)):
        inner = ", ".join(_arg(v, names) for v in value)
        return f"[{inner}]" if isinstance(value, list) else f"({inner})"
    return repr(value)


def _lambda_text(f: Any) -> str:
    """The body of a one-line lambda of the table, e.g. ``IBVS(D, 1e-320).velocity(c)``."""
    try:
        line = inspect.getsource(f).strip()
    except (OSError, TypeError):
        return "λ"
    match = re.search(r"lambda\s*\w*\s*:\s*(.+?)\s*,\s*\(\w", line)
    return f"λ c: {match.group(1)}" if match else "λ"


def _call(module: ModuleType, f: Any) -> str:
    name = module._describe(f)
    if name == "<lambda>":
        return _lambda_text(f)
    keywords = getattr(f, "keywords", None)
    if keywords:
        base = name.split("(")[0]
        names = _names(module)
        name = f"{base}({', '.join(f'{k}={_arg(v, names)}' for k, v in keywords.items())})"
    return name.replace("<lambda>", "λ")


def _outcome(f: Any, args: tuple) -> tuple[str, str]:
    try:
        result = f(*args)
    except BaseException as err:  # a PanicException is a BaseException
        message = str(err).replace("\n", " ").replace("|", "\\|")
        if len(message) > 110:
            message = message[:107] + "…"
        return type(err).__name__, message
    if isinstance(result, np.ndarray) and result.dtype.kind in "fc":
        finite = "finite" if np.all(np.isfinite(result)) else "NOT finite"
        return "returned", f"{finite} array {result.shape}"
    return "returned", type(result).__name__


def _expected(exc: Any) -> str:
    if exc is None:
        return "finite or FsvsError"
    if isinstance(exc, tuple):
        return " or ".join(e.__name__ for e in exc)
    return exc.__name__


def rows(module: ModuleType) -> list[tuple[str, ...]]:
    names = _names(module)
    out = []
    tables = [
        ("must raise", module.BAD_INPUTS),
        ("wrong type", [(f, a, TypeError, name) for f, a, name in module.WRONG_TYPES]),
        ("open", [r[:4] for r in module.KNOWN_BUGS]),
        ("extreme", [(f, a, None, None) for f, a in module.EXTREME_VELOCITY_CALLS]),
    ]
    for table, entries in tables:
        for f, args, exc, substring in entries:
            got, message = _outcome(f, args)
            if table == "extreme":
                ok = got != "returned" or message.startswith("finite")
                ok = ok and (got == "returned" or got.endswith("Error"))
            else:
                allowed = exc if isinstance(exc, tuple) else (exc,)
                ok = got in {e.__name__ for e in allowed} and substring in message
            status = (
                ("ok" if ok else "FAILS") if table != "open" else ("open" if not ok else "FIXED")
            )
            argtext = ", ".join(_arg(a, names) for a in args).replace("|", "\\|")
            out.append((table, _call(module, f), argtext, _expected(exc), got, message, status))
    return out


def markdown(module: ModuleType) -> str:
    table = rows(module)
    counts: dict[str, int] = {}
    for r in table:
        counts[r[0]] = counts.get(r[0], 0) + 1
    failing = sum(1 for r in table if r[6] in ("FAILS", "FIXED"))
    lines = [
        f"{len(table)} inputs: {counts.get('must raise', 0)} that must raise the documented "
        f"error, {counts.get('wrong type', 0)} of a wrong type (a TypeError naming the "
        f"argument), {counts.get('open', 0)} still open (strict xfails), "
        f"{counts.get('extreme', 0)} extreme but valid inputs of the laws "
        f"(a finite velocity or an error). Out of line with the tests now: {failing}.",
        "",
        "| # | table | call | arguments | expected | raises | message | status |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, (kind, call, args, expected, got, message, status) in enumerate(table, 1):
        lines.append(
            f"| {i} | {kind} | `{call}` | {args} | {expected} | {got} | {message} | {status} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", metavar="FILE", help="replace the marked table in FILE")
    args = parser.parse_args(argv)
    text = markdown(_load_table())
    if not args.write:
        sys.stdout.write(text)
        return 0
    path = Path(args.write)
    page = path.read_text()
    if BEGIN not in page or END not in page:
        raise SystemExit(f"{path} lacks the {BEGIN} / {END} markers")
    head, rest = page.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f"{head}{BEGIN}\n{text}{END}{tail}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
