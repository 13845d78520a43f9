"""Campaign results: the per-run rows, the per-method summary and their files.

``trials.csv``, ``summary.csv`` and ``summary.md`` are documented in
``docs/campaign.md``; :func:`read_trials` reads a ``trials.csv`` back.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from ..config.campaign import Campaign, Range
from .sampling import Start, sample_starts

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
    "joint_limit_rate",
    "error_rate",
)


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
        ``joint_limit`` (on an arm), ``error``).  Medians and 95th percentiles
        (``numpy.percentile``, linear) of the iterations, final errors, line deviation
        and path length are over the converged runs only (NaN when none converged).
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
                    "joint_limit_rate": rate("joint_limit"),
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
            "path length median (m) | target lost | diverged | max iterations | joint limit | "
            "error |",
            "|---|" + "---:|" * 15,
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
                _percent(row["joint_limit_rate"]),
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
        from .plots import plot_success_rate  # (fsvs.campaign.plots imports this module)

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
