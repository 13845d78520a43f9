"""Frame to velocity through the fsvs Python API, per image size and contour size N.

For each image size (320x240, 640x480, 1280x960, 1920x1080; a camera with the field
of view of the paper's 640x480, fx = 800 camera, so that the target of radius about
8 cm at 0.45 m is about 150 px at 640x480) and N (64, 256, 1024), times:

* ``render``: ``fsvs.imaging.render_target`` (default quality: exact coverage, sharp);
* ``extract``: ``fsvs.imaging.extract_contour(image, camera, N)`` (the core's
  sub-pixel extraction, then normalized coordinates and N points by arc length);
* ``register``: ``fsvs.ContourRegistration(desired).register(current)`` (the
  correspondence-free homography, shift and point-to-curve RMS);
* ``law``: ``fsvs.CorrespondenceFreeIBVS(desired, depth).velocity(current)``;
* ``frame``: extract + law, and ``frame+reg``: extract + register + law, as one call
  sequence (what a camera loop does per frame).

Timing: ``time.perf_counter_ns`` around each call, after a warm-up call; the median
(and p99) over ``--repeats`` calls, in milliseconds.

Run: ``python benches/frame_to_velocity.py`` (after ``maturin develop --release``);
``--markdown`` prints the table of BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import platform
import time
from functools import partial
from typing import Any, Callable

import fsvs
import numpy as np
from fsvs import imaging

SIZES = ((320, 240), (640, 480), (1280, 960), (1920, 1080))
POINTS = (64, 256, 1024)


def target(n: int = 720) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = 0.08 * (1.0 + 0.2 * np.cos(2 * t) + 0.1 * np.sin(3 * t) + 0.05 * np.cos(5 * t))
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def timed(f: Callable[[], Any], repeats: int) -> tuple[float, float]:
    f()  # warm-up (plans, buffers)
    samples = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter_ns()
        f()
        samples[i] = time.perf_counter_ns() - t0
    return float(np.median(samples)) / 1e6, float(np.percentile(samples, 99)) / 1e6


def measure(
    image: np.ndarray, desired_image: np.ndarray, camera: Any, n: int, repeats: int
) -> dict[str, tuple[float, float]]:
    """The stage timings of one image size and N (every closure bound to its arguments)."""
    desired = imaging.extract_contour(desired_image, camera, n)
    law = fsvs.CorrespondenceFreeIBVS(desired, 0.43)
    reg = fsvs.ContourRegistration(desired)
    current = imaging.extract_contour(image, camera, n)

    def frame() -> Any:
        return law.velocity(imaging.extract_contour(image, camera, n))

    def frame_reg() -> Any:
        c = imaging.extract_contour(image, camera, n)
        reg.register(c)
        return law.velocity(c)

    return {
        "extract": timed(lambda: imaging.extract_contour(image, camera, n), repeats),
        "register": timed(lambda: reg.register(current), repeats),
        "law": timed(lambda: law.velocity(current), repeats),
        "frame": timed(frame, repeats),
        "frame+reg": timed(frame_reg, repeats),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    contour = target()
    desired_pose = fsvs.pose_to_matrix(np.array([0.0, 0.0, 0.43, 0.0, 0.0, 0.0]))
    current_pose = fsvs.pose_to_matrix(np.array([0.02, -0.01, 0.45, 8.0, -6.0, 20.0]))
    rows = []
    for w, h in SIZES:
        f = 800.0 * w / 640.0
        camera = (fsvs.CameraIntrinsics(f, f, w / 2.0, h / 2.0), w, h)
        image = imaging.render_target(current_pose, contour, camera)
        desired_image = imaging.render_target(desired_pose, contour, camera)
        render = timed(partial(imaging.render_target, current_pose, contour, camera), args.repeats)
        for n in POINTS:
            row: dict[str, Any] = {"size": f"{w}x{h}", "n": n, "render": render}
            row.update(measure(image, desired_image, camera, n, args.repeats))
            rows.append(row)
            if not args.markdown:
                cells = ", ".join(
                    f"{k} {v[0]:.3f}/{v[1]:.3f}" for k, v in row.items() if isinstance(v, tuple)
                )
                print(f"{row['size']} N={n}: {cells} ms (p50/p99)", flush=True)
    if args.markdown:
        print(f"Python {platform.python_version()}, fsvs {fsvs.__version__}, medians (p99) in ms")
        print()
        keys = ("render", "extract", "register", "law", "frame", "frame+reg")
        print("| image | N | " + " | ".join(keys) + " |")
        print("|---|---|" + "---|" * len(keys))
        for row in rows:
            cells = " | ".join(f"{row[k][0]:.3f} ({row[k][1]:.3f})" for k in keys)
            print(f"| {row['size']} | {row['n']} | {cells} |")


if __name__ == "__main__":
    main()
