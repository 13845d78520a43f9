"""Noise and blur study of the correspondence-free servo from pixels (docs/images.md).

The paper's Fig. 5 start (``paper-fig5-correspondence-free``: a blob of radius
8 cm at 1 m, 640x480 camera, fx = 800, the desired contour listed 20 samples
late) run with ``features = "image"``: every step renders the camera image, extracts
the contour and servoes with the correspondence-free law (``[image] error =
"normal"``, see docs/images.md).  Grid: render blur 1 and 2 pixels x noise 0, 0.5,
1, 2 pixel-equivalents (``[noise] pixel_sigma``, converted to grey levels by
``fsvs.imaging.grey_noise_for_pixel_sigma``), several noise seeds per cell, the
same extraction for every cell (``--smooth`` pixels of Gaussian pre-smoothing,
default 2), the scenario's own tolerance (1e-6) and at most 1500 steps (60 s of
servoing).  The same starts with ``features = "points"`` and the same
``pixel_sigma`` as point noise are the reference rows.

    .venv/bin/python docs/scripts/image_study.py --out image_study.json

prints one JSON line per run, then the Markdown table of docs/images.md (a run
from images takes 15-60 s on one core; the whole study about half an hour).
``--accuracy`` prints the extraction-accuracy tables of docs/images.md instead.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

import numpy as np
from fsvs.config import builtin_scenario_path, read_scenario_dict, scenario_from_dict
from fsvs.imaging import grey_noise_for_pixel_sigma
from fsvs.sim import simulate

BLURS = (1.0, 2.0)
NOISES = (0.0, 0.5, 1.0, 2.0)
#: success: the run neither lost the target nor diverged, and ends this close to the goal
SUCCESS_M = 0.005
SUCCESS_DEG = 0.5


def run_one(
    features: str, blur: float, noise: float, seed: int, smooth: float, max_iterations: int
) -> dict[str, Any]:
    data = read_scenario_dict(builtin_scenario_path("paper-fig5-correspondence-free"))
    data["name"] = f"study-{features}-blur{blur:g}-noise{noise:g}-seed{seed}"
    data["features"] = features
    data["seed"] = seed
    data["max_iterations"] = max_iterations
    if noise > 0.0:
        data["noise"] = {"pixel_sigma": noise}
    if features == "image":
        data["image"] = {"blur_sigma": blur, "smooth_sigma": smooth}
    started = time.perf_counter()
    result = simulate(scenario_from_dict(data))
    # with noise the pose keeps moving: also report the median over the last 100 samples
    cdMo = result.cdMo
    tail = result.poses[-100:]
    translations = [float(np.linalg.norm((cdMo @ np.linalg.inv(p))[:3, 3])) for p in tail]
    ok = (
        result.status in ("converged", "max_iterations")
        and result.final_translation_error_m < SUCCESS_M
        and result.final_rotation_error_deg < SUCCESS_DEG
    )
    return {
        "features": features,
        "blur": blur,
        "noise_px": noise,
        "seed": seed,
        "status": result.status,
        "iterations": result.iterations,
        "translation_mm": 1e3 * result.final_translation_error_m,
        "rotation_deg": result.final_rotation_error_deg,
        "tail_median_translation_mm": 1e3 * float(np.median(translations)),
        "shift": result.shift,
        "success": bool(ok),
        "seconds": time.perf_counter() - started,
    }


def cell(rows: list[dict[str, Any]]) -> str:
    good = [r for r in rows if r["status"] not in ("target_lost", "diverged")]
    rate = f"{sum(r['success'] for r in rows)}/{len(rows)}"
    if not good:
        return f"lost ({rate})"
    t = float(np.mean([r["translation_mm"] for r in good]))
    a = float(np.mean([r["rotation_deg"] for r in good]))
    t_text = f"{t:.2f}" if t >= 0.1 else f"{t:.2g}"
    a_text = f"{a:.3f}" if a >= 0.001 else f"{a:.1g}"
    return f"{t_text} mm, {a_text}° ({rate})"


def _signed_distance(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    import cv2

    poly = polygon.astype(np.float32).reshape(-1, 1, 2)
    return np.array([-cv2.pointPolygonTest(poly, (float(u), float(v)), True) for u, v in points])


def accuracy() -> None:
    """The extraction-accuracy tables of docs/images.md (``--accuracy``)."""
    import fsvs
    from fsvs import imaging
    from fsvs.config import Target, targets

    intrinsics = fsvs.CameraIntrinsics(800.0, 800.0, 320.0, 240.0)
    cam = (intrinsics, 640, 480)
    poses = {
        "fronto-parallel": [0.003, 0.002, 1.0, 0, 0, 0],
        "tilted": [0.05, -0.03, 0.9, 20, -15, 30],
    }
    print("| target | view | blur σ | RMS (px) | mean (px) | max (px) |")
    print("|---|---|---|---|---|---|")
    for shape, extra in (("blob", {"seed": 3}), ("circle", {}), ("rectangle", {})):
        contour = targets.make_target(Target(shape=shape, n_points=100, size=0.08, **extra))
        for view, vector in poses.items():
            cMo = fsvs.pose_to_matrix(np.array(vector, dtype=np.float64))
            truth, _ = imaging.project_pixels(cMo, contour, intrinsics)
            for blur in (0.0, 1.0, 2.0):
                image = imaging.render_target(cMo, contour, cam, blur_sigma=blur)
                d = _signed_distance(imaging.contour_pixels(image).points, truth)
                rms, mean, worst = np.sqrt(np.mean(d**2)), np.mean(d), np.max(np.abs(d))
                print(f"| {shape} | {view} | {blur:g} | {rms:.3f} | {mean:+.3f} | {worst:.3f} |")
    # jitter: 41 renders while the target moves 2 mm (1.6 px) sideways
    contour = targets.make_target(Target(shape="blob", n_points=100, size=0.08, seed=3))
    print()
    print("| render | jitter of the 100 samples (px RMS) |")
    print("|---|---|")
    for blur in (0.0, 1.0):
        rows = []
        for dx in np.linspace(0.0, 0.002, 41):
            cMo = fsvs.pose_to_matrix(np.array([dx, 0.001, 1.0, 3.0, 2.0, 5.0]))
            image = imaging.render_target(cMo, contour, cam, blur_sigma=blur)
            found = imaging.contour_pixels(image)
            points, _ = fsvs.project_points(cMo, np.column_stack([contour, np.zeros(100)]))
            normalized = np.asarray(intrinsics.pixels_to_normalized(found.points))
            rows.append(imaging.anchor_contour(normalized, np.asarray(points)[0], 100).reshape(-1))
        x = np.linspace(0.0, 1.0, 41)
        basis = np.column_stack([np.ones(41), x, x**2])
        flat = np.array(rows)
        coef, *_ = np.linalg.lstsq(basis, flat, rcond=None)
        jitter = np.sqrt(np.mean((flat - basis @ coef) ** 2)) * 800
        print(f"| blur {blur:g} px | {jitter:.4f} |")
    # noise: per-sample error of the extracted contour against the noise-free one
    print()
    print("| blur σ | noise (px) | grey levels | normal error (px RMS) | 2-D error (px RMS) |")
    print("|---|---|---|---|---|")
    cMo = fsvs.pose_to_matrix(np.array([0.01, 0.005, 1.0, 3.0, 2.0, 5.0]))
    points, _ = fsvs.project_points(cMo, np.column_stack([contour, np.zeros(100)]))
    anchor = np.asarray(points)[0]
    for blur in BLURS:
        clean = imaging.render_target(cMo, contour, cam, blur_sigma=blur)
        found = imaging.contour_pixels(clean, smooth_sigma=2.0, levels=(50, 200))
        ref = imaging.anchor_contour(
            np.asarray(intrinsics.pixels_to_normalized(found.points)), anchor, 100
        )
        normals = imaging.contour_normals(ref)
        for noise in NOISES[1:]:
            grey = grey_noise_for_pixel_sigma(noise, 150.0, blur)
            normal, full = [], []
            for seed in range(8):
                image = imaging.render_target(
                    cMo, contour, cam, blur_sigma=blur, noise=grey, seed=seed
                )
                found = imaging.contour_pixels(image, smooth_sigma=2.0, levels=(50, 200))
                c = imaging.anchor_contour(
                    np.asarray(intrinsics.pixels_to_normalized(found.points)), anchor, 100
                )
                normal.append(np.sqrt(np.mean(np.sum((c - ref) * normals, axis=1) ** 2)) * 800)
                full.append(np.sqrt(np.mean(np.sum((c - ref) ** 2, axis=1))) * 800)
            errors = f"{np.mean(normal):.3f} | {np.mean(full):.3f}"
            print(f"| {blur:g} | {noise:g} | {grey:.1f} | {errors} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="noise seeds per noisy cell")
    parser.add_argument("--max-iterations", type=int, default=1500)
    parser.add_argument("--smooth", type=float, default=2.0, help="extraction pre-smoothing")
    parser.add_argument("--out", help="write every run as JSON here")
    parser.add_argument(
        "--accuracy", action="store_true", help="print the extraction-accuracy tables instead"
    )
    args = parser.parse_args()
    if args.accuracy:
        accuracy()
        return
    rows: list[dict[str, Any]] = []
    for features in ("image", "points"):
        blurs = BLURS if features == "image" else (0.0,)
        for blur in blurs:
            for noise in NOISES:
                seeds = range(args.seeds) if noise > 0.0 else range(1)
                for seed in seeds:
                    row = run_one(features, blur, noise, seed, args.smooth, args.max_iterations)
                    rows.append(row)
                    print(json.dumps(row), flush=True)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as handle:
            json.dump(rows, handle, indent=1)
    contrast = 150.0
    header = "| features | blur σ (px) | " + " | ".join(f"noise {n:g} px" for n in NOISES) + " |"
    print()
    print(header)
    print("|" + "---|" * (2 + len(NOISES)))
    for features, blurs in (("image", BLURS), ("points", (0.0,))):
        for blur in blurs:
            cells = [
                cell(
                    [
                        r
                        for r in rows
                        if r["features"] == features and r["blur"] == blur and r["noise_px"] == n
                    ]
                )
                for n in NOISES
            ]
            label = f"{blur:g}" if features == "image" else "–"
            print(f"| {features} | {label} | " + " | ".join(cells) + " |")
    print()
    for blur in BLURS:
        grey = ", ".join(
            f"{n:g} px = {grey_noise_for_pixel_sigma(n, contrast, blur):.1f}" for n in NOISES[1:]
        )
        print(f"grey-level noise at blur {blur:g} px (contrast {contrast:g}): {grey}")
    print(f"success: final error < {SUCCESS_M * 1e3:g} mm and < {SUCCESS_DEG:g}°")
    if any(math.isnan(r["translation_mm"]) for r in rows):
        print("(some runs ended with a non-finite pose)")


if __name__ == "__main__":
    main()
