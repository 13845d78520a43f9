"""The metrics of a run from its samples (``docs/scenarios.md``, "Metrics").

From ``cdMc_k = goal @ inv(cMo_k)`` (the camera in the desired camera frame, or in a
symmetry twin's goal frame; its translation is the camera centre ``c_k``, metres).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

from .._fsvs import FourierIBVS
from ..geometry import invert_pose, polyline_distance, rotation_angle_deg, segment_distance

__all__ = ["CameraPath", "camera_path", "path_arrays", "path_sample", "shift_summary"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class CameraPath:
    """The camera centres ``(T, 3)`` of a run and the pose metrics of its last sample."""

    centres: Array
    translation_error_m: float
    rotation_error_deg: float
    length_m: float
    #: max distance of the centres from the segment c_0 -> goal (metres)
    max_line_deviation_m: float

    def max_polyline_deviation(self, waypoints: Array) -> float:
        """Max distance (metres) of the centres from the polyline c_0 -> waypoints (K, 3)
        -> goal."""
        polyline = np.vstack([self.centres[:1], waypoints, np.zeros(3)[None, :]])
        return float(np.max(polyline_distance(self.centres, polyline)))


def camera_path(poses: Sequence[Array], goal_pose: Array) -> CameraPath:
    """The centres and pose metrics of the samples ``cMo_k`` (4x4 each) against ``goal_pose``
    (the desired ``cdMo`` or a twin's; non-finite final pose: NaN errors)."""
    inverses = np.stack([invert_pose(p) for p in poses])
    cdMc = np.einsum("ij,tjk->tik", goal_pose, inverses)
    centres = cdMc[:, :3, 3].copy()
    final = cdMc[-1]
    finite_final = bool(np.all(np.isfinite(final)))
    steps = np.linalg.norm(np.diff(centres, axis=0), axis=1)
    return CameraPath(
        centres=centres,
        translation_error_m=float(np.linalg.norm(final[:3, 3])) if finite_final else math.nan,
        rotation_error_deg=rotation_angle_deg(final) if finite_final else math.nan,
        length_m=float(np.sum(steps)) if len(steps) else 0.0,
        max_line_deviation_m=float(np.max(segment_distance(centres, centres[0], np.zeros(3)))),
    )


def shift_summary(shifts: npt.NDArray[np.int64], true_shift: int) -> dict[str, int]:
    """Correspondence-free: the true shift and the first and final estimates (-1: none)."""
    known = shifts[shifts >= 0]
    return {
        "true": int(true_shift),
        "first": int(known[0]) if len(known) else -1,
        "final": int(known[-1]) if len(known) else -1,
    }


def path_sample(law: Any, evaluated: bool, n_points: int) -> tuple[Array, Array, bool]:
    """Path following: the law's weights (2N), desired twist (6) and bound flag of its
    last call; NaN and False when it was not evaluated (or failed) at this sample."""
    if not evaluated:
        return np.full(2 * n_points, np.nan), np.full(6, np.nan), False
    return (
        np.array(law.weights, dtype=np.float64),
        np.array(law.desired_velocity, dtype=np.float64),
        bool(law.bound_active),
    )


def path_arrays(
    samples: Optional[list[tuple[Array, Array, bool]]], desired: Array
) -> dict[str, Any]:
    """Path following: the per-sample (weights (2N,), desired twist (6,), bound flag) of a
    run as result arrays; ``desired`` is the (N, 2) desired contour."""
    if samples is None:
        return {}
    # The law orders its weights like Fourier IBVS with all N frequencies: 0, 1, -1, 2, ...
    frequencies = np.asarray(FourierIBVS(desired, 1.0).selected_frequencies)
    return {
        "weights": np.array([w for w, _, _ in samples], dtype=np.float64).reshape(
            -1, 2 * len(desired)
        ),
        "weight_frequencies": np.repeat(frequencies.astype(np.int64), 2),
        "desired_velocities": np.array([v for _, v, _ in samples], dtype=np.float64).reshape(-1, 6),
        "bound_active": np.array([b for _, _, b in samples], dtype=np.bool_),
    }
