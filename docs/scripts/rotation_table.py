"""Print the Markdown table of docs/straight-line.md: Fourier-Taylor rotation estimation.

For synthetic pure camera rotations (no translation) of 1 to 30 degrees about x,
about y, about the oblique axis (1, 1, 0)/sqrt(2) and about (1, 1, 1)/sqrt(3), the
error of ``fsvs.estimate_rotation`` after ONE Taylor step (``max_iterations=1``)
and after iterating (Algorithm 2, the default 50 iterations, tolerance 1e-7 deg),
for the models "rotation" (the paper's eq. 15, k = 0 dropped), "pure" and
"general".  The error is the angle of ``R_est @ R_true.T`` in degrees.

The views are computed here with numpy (not with fsvs.warp_rotation): the target
of paper-fig2-straight-line-5dof (a 5-petal flower of radius 0.08 m, 128 points)
1 m in front of the desired camera, and the same points seen from a camera
rotated by ``R_true`` = dRc about its centre (camera frame x right, y down, z forward).

Run from the repository root:

    .venv/bin/python docs/scripts/rotation_table.py
    .venv/bin/python docs/scripts/rotation_table.py --shape blob --size 0.03 --centre 0.1 -0.05

``--centre`` moves the target in the desired view (normalized coordinates) and
``--size`` sets its radius in metres (at 1 m: about the angular radius in radians).
"""

from __future__ import annotations

import argparse
import math

import fsvs
import numpy as np
from fsvs.config import Target
from fsvs.config.targets import make_target

ANGLES_DEG = (1.0, 2.0, 5.0, 10.0, 20.0, 30.0)
AXES = {
    "x": (np.array([1.0, 0.0, 0.0]), "xy"),
    "y": (np.array([0.0, 1.0, 0.0]), "xy"),
    "xy (1,1,0)/√2": (np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0), "xy"),
    "xyz (1,1,1)/√3": (np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0), "xyz"),
}
MODELS = ("rotation", "pure", "general")
LIMIT_DEG = 0.01


def rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` (radians) about the unit ``axis`` (Rodrigues' formula)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def angle_deg(rotation: np.ndarray) -> float:
    """The rotation angle of a 3x3 rotation matrix, degrees."""
    cosine = np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0)
    sine = (
        np.linalg.norm(
            [
                rotation[2, 1] - rotation[1, 2],
                rotation[0, 2] - rotation[2, 0],
                rotation[1, 0] - rotation[0, 1],
            ]
        )
        / 2.0
    )
    return math.degrees(math.atan2(sine, cosine))


def views(shape: str, size: float, centre: tuple[float, float], n_points: int):
    """Object points 1 m in front of the desired camera (centred at ``centre``, normalized)."""
    planar = make_target(Target(shape=shape, n_points=n_points, size=size, seed=3))
    points = np.column_stack(
        [planar[:, 0] + centre[0], planar[:, 1] + centre[1], np.ones(len(planar))]
    )
    return points  # desired camera frame, metres


def project(points: np.ndarray) -> np.ndarray:
    return points[:, :2] / points[:, 2:3]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shape", default="flower", help="target shape (default: flower)")
    parser.add_argument("--size", type=float, default=0.08, help="radius, metres (0.08)")
    parser.add_argument("--centre", type=float, nargs=2, default=(0.0, 0.0), metavar=("X", "Y"))
    parser.add_argument("--n-points", type=int, default=128)
    args = parser.parse_args()

    desired_3d = views(args.shape, args.size, tuple(args.centre), args.n_points)
    desired = project(desired_3d)
    header = ["axis", "angle (°)"]
    for model in MODELS:
        header += [f"{model}: 1 step", f"{model}: iterated (it.)"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    failures = []
    for name, (axis, axes) in AXES.items():
        for angle in ANGLES_DEG:
            true = rodrigues(axis, math.radians(angle))  # dRc: P_d = R P_c
            current = project(desired_3d @ true)  # P_c = R^T P_d, row-wise
            cells = [name, f"{angle:g}"]
            for model in MODELS:
                one = fsvs.estimate_rotation(
                    current, desired, axes=axes, model=model, max_iterations=1
                )
                full = fsvs.estimate_rotation(current, desired, axes=axes, model=model)
                e1 = angle_deg(one.matrix @ true.T)
                e = angle_deg(full.matrix @ true.T)
                mark = "" if e < LIMIT_DEG else " **✗**"
                if e >= LIMIT_DEG:
                    failures.append(f"{model}, {name}, {angle:g}°: {e:.3g}°")
                cells += [f"{e1:.3g}", f"{e:.1e} ({full.iterations}){mark}"]
            print("| " + " | ".join(cells) + " |")
    print()
    if failures:
        print(f"Iterated error ≥ {LIMIT_DEG}° ({len(failures)}): " + "; ".join(failures))
    else:
        print(f"Every iterated estimate is within {LIMIT_DEG}° of the true rotation.")


if __name__ == "__main__":
    main()
