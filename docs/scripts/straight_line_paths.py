"""Print the path tables of docs/straight-line.md: straight-line servo vs IBVS.

Every run uses the camera, target and goal of the built-in scenario
paper-fig2-straight-line-5dof (a 5-petal flower of radius 0.08 m, 128 points,
1 m in front of the desired camera; gain 0.5, dt 0.04 s, tolerance 1e-6) unless
``--target blob`` (the seed-3 blob of the same radius) is given:

1. the paper's Figs. 2 vs 3 (5-DOF, the built-in scenarios as they are);
2. 6-DOF starts orbiting the target at 1 m: ``cdMc = [c, R]`` with
   ``R = exp(tilt * (cos a, sin a, 0)) @ Rz(15 deg)`` and ``c = (0,0,1) - R (0,0,1)``
   (:func:`fsvs.viz.paper_figures.orbit_start`), for the straight-line servo with the
   default estimator (``auto`` = homography with all six DOF), with
   ``estimator="fourier"``, and for IBVS;
3. the pure 90 deg turn about the optical axis, ``cdMc = [0, 0, 0, 0, 0, 90]``;
4. with ``--dt``: the orbit start tilt 30 deg about x at dt = 0.04, 0.02, 0.01 s.

Run from the repository root (a few minutes on one core):

    .venv/bin/python docs/scripts/straight_line_paths.py
    .venv/bin/python docs/scripts/straight_line_paths.py --target blob
    .venv/bin/python docs/scripts/straight_line_paths.py --dt
"""

from __future__ import annotations

import argparse
from typing import Optional

import fsvs
from fsvs.config import builtin_scenario_path
from fsvs.sim import SimulationResult
from fsvs.viz.paper_figures import FIG2_SCENARIO, FIG3_SCENARIO, orbit_start, run_start

TILTS = (20.0, 25.0, 30.0)
AXES_DEG = (0.0, 60.0, 120.0)
BLOB = {"shape": "blob", "seed": 3, "n_points": 128, "size": 0.08}
METHODS = (
    ("straight-line", None, "straight-line (auto)"),
    ("straight-line", "fourier", "straight-line (fourier)"),
    ("ibvs", None, "IBVS"),
)


def cell(result: SimulationResult) -> str:
    status = "" if result.converged else f" **{result.status}**"
    return (
        f"{result.max_line_deviation_m * 1e3:.3f} mm / {result.path_length_m:.4f} m"
        f" ({result.iterations} it.){status}"
    )


def run(start: list[float], method: str, estimator: Optional[str], target, **kw):
    overrides = dict(kw)
    if target is not None:
        overrides["target"] = target
    return run_start(start, method=method, estimator=estimator, **overrides)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", choices=("flower", "blob"), default="flower")
    parser.add_argument("--dt", action="store_true", help="only the time-step study")
    args = parser.parse_args()
    target = BLOB if args.target == "blob" else None

    if args.dt:
        print("| dt (s) | iterations | max line deviation (mm) | path length (m) |")
        print("|---|---|---|---|")
        for dt in (0.04, 0.02, 0.01):
            r = run(
                orbit_start(30.0, 0.0),
                "straight-line",
                None,
                target,
                dt=dt,
                max_iterations=int(3000 * 0.04 / dt),
            )
            print(
                f"| {dt:g} | {r.iterations} | {r.max_line_deviation_m * 1e3:.3f} | "
                f"{r.path_length_m:.4f} |"
            )
        return

    if target is None:
        print("Figs. 2 vs 3 (5-DOF, built-in scenarios): max line deviation / path length\n")
        print(
            "| run | method | status | iterations | max line deviation (mm) | path length (m) "
            "| final translation error (m) | final rotation error (°) |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for name in (FIG2_SCENARIO, FIG3_SCENARIO):
            r = fsvs.simulate(fsvs.load_scenario(builtin_scenario_path(name)))
            print(
                f"| {name} | {r.method} | {r.status} | {r.iterations} | "
                f"{r.max_line_deviation_m * 1e3:.3f} | {r.path_length_m:.4f} | "
                f"{r.final_translation_error_m:.2e} | {r.final_rotation_error_deg:.2e} |"
            )
        print()

    print(f"6-DOF orbit starts ({args.target}): max line deviation / path length (iterations)\n")
    print("| tilt (°) | tilt axis (°) | " + " | ".join(label for *_, label in METHODS) + " |")
    print("|---|---|" + "---|" * len(METHODS))
    for tilt in TILTS:
        for axis in AXES_DEG:
            start = orbit_start(tilt, axis)
            cells = [cell(run(start, m, e, target)) for m, e, _ in METHODS]
            print(f"| {tilt:g} | {axis:g} | " + " | ".join(cells) + " |", flush=True)
    print()
    print(f"Pure 90° turn about the optical axis ({args.target}): max distance from the start\n")
    print(
        "| method | status | iterations | max distance from the start (mm) | path length (m) "
        "| stop reason |"
    )
    print("|---|---|---|---|---|---|")
    for method, estimator, label in METHODS:
        r = run([0.0, 0.0, 0.0, 0.0, 0.0, 90.0], method, estimator, target)
        reason = r.stop_reason if not r.converged else ""
        print(
            f"| {label} | {r.status} | {r.iterations} | {r.max_line_deviation_m * 1e3:.3f} | "
            f"{r.path_length_m:.4f} | {reason} |"
        )


if __name__ == "__main__":
    main()
