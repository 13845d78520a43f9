"""Print the accuracy and timing tables of the contour registration from rendered images.

The views are those of ``tests/test_registration.py`` (property 2, loaded from there so
that the study and the test measure the same thing): random blobs
(``fsvs.config.targets.blob`` with random seeds, 0.08 m) rendered into 640x480 images of an
f = 800 px camera, the current camera tilted by 0-50 deg about a random in-plane axis,
turned by -180..180 deg in-plane, 0.8-1.3 m away with a few cm of offset; the desired
camera fronto-parallel at 1 m for half of the views, else tilted by 20 deg at 1 m or
by 35 deg at 0.95 m; poses where the target leaves the image are redrawn. Both
contours are extracted with ``fsvs.imaging.extract_contour`` (N = 128 or 256 each,
independent arc-length samplings with different starts), then
``fsvs.register_contours(current, desired)``.

The transfer error of a view: 720 points of the analytic outline projected (numpy)
into the desired view, mapped by the estimated and by the true plane homography; the
largest distance between the two, in pixels. Render settings: ``sharp`` (the package
defaults: supersample 8, no blur, no noise), ``blurred`` (Gaussian blur 1 px) and
``noisy`` (blur 1 px and 0.5 px-equivalent noise, 28.7 grey levels, extracted with the
known levels and 2 px pre-smoothing). Register times: ``time.perf_counter`` around
each ``register_contours`` call (one core); the last table times one call on two
256-point contours.

Run from the repository root:

    .venv/bin/python docs/scripts/registration_study.py
    .venv/bin/python docs/scripts/registration_study.py --views 500 --repeat 1000
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path
from types import ModuleType

import fsvs
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = ("sharp", "blurred", "noisy")


def _load_views() -> ModuleType:
    sys.path.insert(0, str(ROOT / "tests"))
    path = ROOT / "tests" / "test_registration.py"
    spec = importlib.util.spec_from_file_location("test_registration", path)
    if spec is None or spec.loader is None:
        raise SystemExit(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # (dataclasses look their module up)
    spec.loader.exec_module(module)
    return module


def accuracy(t: ModuleType, views: int) -> dict[str, list]:
    """Per setting: rows (transfer px, iterations, seconds, pose errors or None)."""
    rows: dict[str, list] = {}
    print(
        "| render | views | redrawn | max (px) | median (px) | 95% (px) "
        "| median iterations | median register time (ms) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for setting in SETTINGS:
        generated, redrawn = t.rendered_views(setting, views)
        out = []
        for v in generated:
            started = time.perf_counter()
            r = fsvs.register_contours(v.current, v.desired)
            seconds = time.perf_counter() - started
            e = float(np.max(t.transfer_px(r.homography, v.truth, v.outline)))
            pose = None
            if t.DESIRED_POSES[v.desired_index].distance == 1.0:
                n, d = t.numpy_plane(v.dMo)
                cdMc = fsvs.contour_pose(v.current, v.desired, [*n, d])
                pose = t.pose_error(cdMc, v.dMo @ t.rigid_inverse(v.cMo))
            out.append((e, r.iterations, seconds, pose))
        rows[setting] = out
        errors = np.array([row[0] for row in out])
        its = np.array([row[1] for row in out])
        ms = 1e3 * np.array([row[2] for row in out])
        print(
            f"| {setting} | {len(out)} | {redrawn} | {errors.max():.3f} | "
            f"{np.median(errors):.3f} | {np.percentile(errors, 95):.3f} | "
            f"{np.median(its):g} | {np.median(ms):.3f} |"
        )
    return rows


def by_counts(t: ModuleType, views: int, rows: dict[str, list]) -> None:
    """Transfer error by the sample counts (the polyline's chord error shrinks as 1/N^2)."""
    print()
    header = " | ".join(f"N {a}/{b} max / median (px)" for a, b in t.SAMPLE_COUNTS)
    print(f"| render | {header} |")
    print("|---|" + "---|" * len(t.SAMPLE_COUNTS))
    for setting in SETTINGS:
        generated, _ = t.rendered_views(setting, views)
        cells = []
        for counts in t.SAMPLE_COUNTS:
            e = np.array(
                [
                    row[0]
                    for v, row in zip(generated, rows[setting])
                    if (v.n_current, v.n_desired) == counts
                ]
            )
            cells.append(f"{e.max():.3f} / {np.median(e):.3f}" if len(e) else "–")
        print(f"| {setting} | " + " | ".join(cells) + " |")


def poses(rows: dict[str, list]) -> None:
    print()
    print(
        "| render | views (desired at 1 m) | translation median (mm) | 95% (mm) | max (mm) "
        "| rotation median (deg) | 95% (deg) | max (deg) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for setting in SETTINGS:
        p = [row[3] for row in rows[setting] if row[3] is not None]
        t_mm = 1e3 * np.array([a for a, _ in p])
        deg = np.array([b for _, b in p])
        print(
            f"| {setting} | {len(p)} | {np.median(t_mm):.2f} | {np.percentile(t_mm, 95):.2f} | "
            f"{t_mm.max():.2f} | {np.median(deg):.3f} | {np.percentile(deg, 95):.3f} | "
            f"{deg.max():.3f} |"
        )


def _normal_errors(points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """Distance (normalized units) of each point to the closed polygon ``outline``."""
    a, b = outline, np.roll(outline, -1, axis=0)
    best = np.full(len(points), np.inf)
    for ai, bi in zip(a, b):
        ab = bi - ai
        along = np.clip((points - ai) @ ab / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - ai - along[:, None] * ab, axis=1))
    return best


def _crb_translation(t: ModuleType, v: object, n_points: int, sigma: float) -> float:
    """Cramér-Rao standard deviation (m) of ``ctd`` from n_points desired points mapped
    onto the current contour, with white normal noise of ``sigma`` (normalized units)."""
    n, d = t.numpy_plane(v.dMo)  # type: ignore[attr-defined]
    cMd = t.rigid_inverse(v.dMo @ t.rigid_inverse(v.cMo))  # type: ignore[attr-defined]
    xd = t.pinhole(v.dMo, t.blob_outline(v.seed, n_points))  # type: ignore[attr-defined]
    xd = np.column_stack([xd, np.ones(len(xd))])

    def mapped(x: np.ndarray) -> np.ndarray:
        w = x[:3]  # first order: the central difference at 0 is exact
        r = (np.eye(3) + np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])) @ cMd[
            :3, :3
        ]
        q = xd @ (r + np.outer(cMd[:3, 3] + x[3:], n) / d).T
        return q[:, :2] / q[:, 2:]

    p0 = mapped(np.zeros(6))
    tangent = np.roll(p0, -1, axis=0) - np.roll(p0, 1, axis=0)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    jac = np.empty((len(p0), 6))
    for k in range(6):
        e = np.zeros(6)
        e[k] = 1e-7
        jac[:, k] = np.sum((mapped(e) - mapped(-e)) * normal, axis=1) / 2e-7
    cov = sigma**2 * np.linalg.inv(jac.T @ jac)
    return float(np.sqrt(np.trace(cov[3:, 3:])))


def pose_floor(t: ModuleType) -> None:
    """contour_pose from the sharp views at 1 m with both contours extracted at N points,
    next to the Cramér-Rao bound of N points with the extraction's measured error."""
    print()
    print(
        "| N per contour | views | extraction RMS (px) | translation median / max (mm) "
        "| rotation median / max (deg) | over 1 mm or 0.1 deg | CRB translation std "
        "median / max (mm) |"
    )
    print("|---|---|---|---|---|---|---|")
    for n_points in (128, 256, 512):
        triples = t.pose_views(n_points)
        errors, residuals, bounds = [], [], []
        for v, current, desired in triples:
            n, d = t.numpy_plane(v.dMo)
            cdMc = fsvs.contour_pose(current, desired, [*n, d])
            errors.append(t.pose_error(cdMc, v.dMo @ t.rigid_inverse(v.cMo)))
            outline_c = t.pinhole(v.cMo, t.blob_outline(v.seed, t.OUTLINE_POINTS))
            e_c = _normal_errors(current, outline_c)
            e_d = _normal_errors(desired, v.outline)
            sigma = float(np.sqrt(np.mean(e_c**2) + np.mean(e_d**2)))
            residuals.append(sigma / np.sqrt(2.0))
            bounds.append(_crb_translation(t, v, n_points, sigma))
        err = np.array(errors)
        mm, deg, crb = 1e3 * err[:, 0], err[:, 1], 1e3 * np.array(bounds)
        over = int(np.sum((mm > 1.0) | (deg > 0.1)))
        print(
            f"| {n_points} | {len(triples)} | {np.median(residuals) * t.FOCAL_PX:.4f} | "
            f"{np.median(mm):.3f} / {mm.max():.3f} | {np.median(deg):.4f} / {deg.max():.4f} | "
            f"{over} | {np.median(crb):.3f} / {crb.max():.3f} |"
        )


def timing(t: ModuleType, repeat: int) -> None:
    """One call on two N = 256 contours: extracted (sharp renders) and projected points."""
    extracted = next(v for v in t.rendered_views("sharp")[0] if v.n_current == v.n_desired == 256)
    view = t.projected_views()[0]
    planar = t.blob_outline(view.seed, 256)
    projected_desired = t.pinhole(t.DESIRED_POSES[view.desired_index].matrix, planar)
    projected_current = np.roll(t.pinhole(view.pose.matrix, planar), 97, axis=0)
    pairs = {
        "extracted from two renders": (extracted.current, extracted.desired),
        "projected points, rolled": (projected_current, projected_desired),
    }
    print()
    print("| contours (N = 256 each) | call | iterations | candidates | median (ms) | min (ms) |")
    print("|---|---|---|---|---|---|")
    for label, (current, desired) in pairs.items():
        reg = fsvs.ContourRegistration(desired)
        calls = {
            "register_contours": lambda c=current, d=desired: fsvs.register_contours(c, d),
            "ContourRegistration.register": lambda c=current, r=reg: r.register(c),
        }
        for name, call in calls.items():
            result = call()
            times = []
            for _ in range(repeat):
                started = time.perf_counter()
                call()
                times.append(time.perf_counter() - started)
            ms = 1e3 * np.array(times)
            print(
                f"| {label} | `{name}` | {result.iterations} | {result.candidates} | "
                f"{np.median(ms):.3f} | {ms.min():.3f} |"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--views", type=int, default=200, help="views per render setting")
    parser.add_argument("--repeat", type=int, default=300, help="calls per timing row")
    args = parser.parse_args()
    t = _load_views()
    started = time.perf_counter()
    rows = accuracy(t, args.views)
    by_counts(t, args.views, rows)
    poses(rows)
    pose_floor(t)
    timing(t, args.repeat)
    print()
    print(
        f"transfer error: 720 outline points, estimated vs true homography, f = "
        f"{t.FOCAL_PX:g} px; N a/b: current/desired points; poses: contour_pose against "
        f"dMo inv(cMo); {time.perf_counter() - started:.0f} s in all"
    )


if __name__ == "__main__":
    main()
