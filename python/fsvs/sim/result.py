"""Records of a run and its result: the statuses, :class:`SimulationResult` and its files.

Frames and units as in :mod:`fsvs.sim.simulator`: normalized image points, depths
in metres, poses ``cMo`` 4x4, velocity screws in m/s and rad/s.  ``result.json``
and ``trajectory.npz`` are documented in ``docs/scenarios.md``.
"""

from __future__ import annotations

import json
import math
import os
import secrets
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, Callable, Optional, Union

import numpy as np
import numpy.typing as npt

from ..config.model import Scenario

Array = npt.NDArray[np.float64]


class Status(str, Enum):
    """How a run stopped (``docs/scenarios.md``, "Stops"); a ``str``, so it compares
    equal to, prints as and is written to ``result.json`` / ``trials.csv`` as its value."""

    CONVERGED = "converged"
    MAX_ITERATIONS = "max_iterations"
    TARGET_LOST = "target_lost"
    DIVERGED = "diverged"
    #: on an arm (``[robot]``): a step would have crossed a joint position limit
    #: (``docs/robot.md``); ``result.robot["joint_limit"]`` names the joint
    JOINT_LIMIT = "joint_limit"
    #: campaigns only: the run raised before or while running (``docs/campaign.md``)
    ERROR = "error"

    def __str__(self) -> str:
        return str(self.value)

    def __format__(self, spec: str) -> str:
        return format(str(self.value), spec)


#: The statuses a simulation ends with, in the order of ``docs/scenarios.md``.
STATUSES = tuple(
    s.value
    for s in (
        Status.CONVERGED,
        Status.MAX_ITERATIONS,
        Status.TARGET_LOST,
        Status.DIVERGED,
        Status.JOINT_LIMIT,
    )
)


@dataclass
class Measurement:
    """One observation at ``cMo``: true and measured (noisy) normalized points, depths (m)."""

    cMo: Array
    true_points: Array
    depths: Array
    points: Array
    pixels: Array
    visible: bool
    reason: str = ""
    #: features = "image": what the law receives, the extracted contour resampled by arc
    #: length from wherever the extractor starts it (no correspondence); None for
    #: features = "points", where the law receives ``points``.
    observed: Optional[Array] = None
    #: features = "image": the extracted outline itself (normalized), for the metrics.
    outline: Optional[Array] = None

    @property
    def law_input(self) -> Array:
        """The contour given to the law: ``observed`` from an image, else ``points``."""
        return self.points if self.observed is None else self.observed


@dataclass
class StepRecord:
    """One control step: the measurement, the law's velocity (raw and applied), timing."""

    k: int
    cMo: Array
    measurement: Measurement
    error_rms: float
    raw_velocity: Array
    velocity: Array
    next_cMo: Array
    elapsed_ns: int
    shift: Optional[int] = None


# --------------------------------------------------------------------------------------------
# The simulator
# --------------------------------------------------------------------------------------------


def finite_or_none(value: Optional[float]) -> Optional[float]:
    """``value`` as a float, or ``None`` when it is ``None`` or not finite (JSON ``null``)."""
    if value is None or not math.isfinite(value):
        return None
    return float(value)


@dataclass
class SimulationResult:
    """The outcome of :func:`fsvs.sim.simulate`: the documented metrics plus the trajectory arrays.

    Arrays have one row per sample ``k = 0..T-1`` (``T = iterations + 1``):
    ``time`` (s), ``poses`` (``cMo``, T x 4 x 4), ``camera_positions`` (camera
    centre in the desired camera frame, T x 3, metres), ``velocities`` (the law's
    screw at each sample, T x 6, m/s and rad/s; applied for ``k < T-1``, zeros
    where the law was not evaluated), ``errors`` (feature RMS, normalized),
    ``points`` (measured normalized image points in true target order, T x N x 2),
    ``shifts`` (correspondence-free: the law's shift estimate, -1 before the first).
    ``desired_points`` are the goal image points in true target order and ``cdMo``
    the target pose in the desired camera frame.  Path following adds
    ``waypoint_index``, ``cosines``, ``weights`` (T x 2N), ``weight_frequencies``
    (2N), ``desired_velocities`` (T x 6) and ``bound_active`` (T,).
    """

    name: str
    method: str
    status: Status
    iterations: int
    final_feature_rms: float
    final_translation_error_m: float
    final_rotation_error_deg: float
    path_length_m: float
    max_line_deviation_m: float
    median_iteration_us: float
    time: Array
    poses: Array
    camera_positions: Array
    velocities: Array
    errors: Array
    points: Array
    desired_points: Array
    cdMo: Array
    stop_reason: str = ""
    shift: Optional[dict[str, int]] = None
    shifts: Optional[npt.NDArray[np.int64]] = None
    waypoints: Optional[dict[str, Union[int, float]]] = None
    waypoint_positions: Optional[Array] = None
    waypoint_index: Optional[npt.NDArray[np.int64]] = None
    cosines: Optional[Array] = None
    #: path following: the law's 2N weights at each sample (T x 2N, NaN where not evaluated),
    #: in the core's layout (Re, Im of each frequency of ``weight_frequencies``).
    weights: Optional[Array] = None
    #: path following: the signed frequency of each weight column (2N,).
    weight_frequencies: Optional[npt.NDArray[np.int64]] = None
    #: path following: the desired twist toward the current waypoint (T x 6, NaN where not
    #: evaluated).
    desired_velocities: Optional[Array] = None
    #: path following: whether a weight bound was active at each sample (T,).
    bound_active: Optional[npt.NDArray[np.bool_]] = None
    #: pbvs: where the pose came from ("contour", "simulator" or "homography").
    pose_source: Optional[str] = None
    #: straight-line and path-following: "estimated" (the contour registration) or "true".
    correspondence: Optional[str] = None
    #: a symmetric target reached at a symmetry twin of the desired pose: its shift k and
    #: rotation about the target normal (the pose metrics are against that twin goal).
    goal_twin: Optional[dict[str, Union[int, float]]] = None
    #: the gain as applied: the constant gain (1/s), or for an adaptive gain its
    #: ``at_zero``, ``at_infinity``, ``slope_at_zero`` and ``last_applied`` (the law's
    #: ``applied_gain`` at the last applied step, None before one).
    gain: Optional[Union[float, dict[str, Optional[float]]]] = None
    #: on an arm (``docs/robot.md``): the model, the joint-limit stop (None, or the joint,
    #: its side and limit), the smallest margin to a position limit, the joint path length,
    #: the smallest manipulability and how often the velocity limits scaled a step.
    robot: Optional[dict[str, Any]] = None
    #: on an arm: the joint angles at each sample (T x dof, rad) ...
    joint_positions: Optional[Array] = None
    #: ... the joint velocities commanded at each sample (T x dof, rad/s; zeros where none
    #: was applied), the manipulability at each sample (T,) and the position limits
    #: (dof x 2, rad: lower, upper).
    joint_velocities: Optional[Array] = None
    manipulability: Optional[Array] = None
    joint_limits: Optional[Array] = None
    scenario: Optional[Scenario] = field(default=None, repr=False)

    @property
    def converged(self) -> bool:
        """True when the run stopped with status ``converged``."""
        return self.status == "converged"

    def to_dict(self) -> dict[str, Any]:
        """The result JSON of docs/scenarios.md (non-finite numbers become ``None``)."""
        data: dict[str, Any] = {
            "name": self.name,
            "method": self.method,
            "status": str(self.status),
            "iterations": int(self.iterations),
            "final_feature_rms": finite_or_none(self.final_feature_rms),
            "final_translation_error_m": finite_or_none(self.final_translation_error_m),
            "final_rotation_error_deg": finite_or_none(self.final_rotation_error_deg),
            "path_length_m": finite_or_none(self.path_length_m),
            "max_line_deviation_m": finite_or_none(self.max_line_deviation_m),
        }
        if self.shift is not None:
            data["shift"] = dict(self.shift)
        if self.waypoints is not None:
            data["waypoints"] = {
                "reached": int(self.waypoints["reached"]),
                "total": int(self.waypoints["total"]),
                "max_path_deviation_m": finite_or_none(
                    float(self.waypoints["max_path_deviation_m"])
                ),
            }
        if self.pose_source is not None:
            data["pose_source"] = self.pose_source
        if self.correspondence is not None:
            data["correspondence"] = self.correspondence
        if self.goal_twin is not None:
            data["goal_twin"] = dict(self.goal_twin)
        if isinstance(self.gain, dict):
            data["gain"] = {k: finite_or_none(v) for k, v in self.gain.items()}
        elif self.gain is not None:
            data["gain"] = finite_or_none(self.gain)
        if self.robot is not None:
            data["robot"] = {
                k: (finite_or_none(v) if isinstance(v, float) else v) for k, v in self.robot.items()
            }
        data["median_iteration_us"] = finite_or_none(self.median_iteration_us)
        return data

    def arrays(self) -> dict[str, npt.NDArray[Any]]:
        """The arrays written to ``trajectory.npz`` (see ``docs/scenarios.md``)."""
        out: dict[str, npt.NDArray[Any]] = {
            "time": self.time,
            "poses": self.poses,
            "camera_positions": self.camera_positions,
            "velocities": self.velocities,
            "errors": self.errors,
            "points": self.points,
            "desired_points": self.desired_points,
            "cdMo": self.cdMo,
        }
        if self.shifts is not None:
            out["shifts"] = self.shifts
        if self.waypoint_positions is not None:
            out["waypoint_positions"] = self.waypoint_positions
        if self.waypoint_index is not None:
            out["waypoint_index"] = self.waypoint_index
        if self.cosines is not None:
            out["cosines"] = self.cosines
        for key in (
            "weights",
            "weight_frequencies",
            "desired_velocities",
            "bound_active",
            "joint_positions",
            "joint_velocities",
            "manipulability",
            "joint_limits",
        ):
            value = getattr(self, key)
            if value is not None:
                out[key] = value
        return out

    def save(self, out_dir: Union[str, Path]) -> tuple[Path, Path]:
        """Write ``result.json`` and ``trajectory.npz`` into ``out_dir`` (created).

        Both files are written to a temporary file in ``out_dir`` first and moved
        into place with :func:`os.replace`, so a reader never sees a partial file.
        """
        directory = Path(out_dir)
        directory.mkdir(parents=True, exist_ok=True)
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"
        json_path = directory / "result.json"
        npz_path = directory / "trajectory.npz"
        arrays = self.arrays()
        # The trajectory first: if it cannot be written, the old result.json is not
        # replaced by one that describes a trajectory that is not there.
        atomic_write(npz_path, lambda f: np.savez_compressed(f, **arrays))  # type: ignore[arg-type]
        atomic_write(json_path, lambda f: f.write(text.encode("utf-8")))
        return json_path, npz_path


def atomic_write(path: Path, write: Callable[[Any], Any]) -> None:
    """Write ``path`` through ``write(binary file)`` to a fresh temporary file beside it,
    then move it into place with :func:`os.replace` (a reader never sees a partial file)."""
    # A fresh temporary file created like a plain open() would create it (mode 0666
    # less the umask, as the figures beside it; mkstemp would make it 0600), then
    # moved into place. O_EXCL with a random name: no other writer's file is reused.
    while True:
        tmp = str(path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:
            continue
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def gain_record(
    scenario: Scenario, last_applied: Optional[float]
) -> Union[float, dict[str, Optional[float]]]:
    """The result's ``gain``: the constant gain, or the adaptive gain's parameters and
    ``last_applied``, the gain the law applied at its last step (None: no step, or a
    law without ``applied_gain``)."""
    if scenario.adaptive_gain is None:
        return float(scenario.gain)
    at_zero, at_infinity, slope_at_zero = scenario.adaptive_gain
    return {
        "at_zero": float(at_zero),
        "at_infinity": float(at_infinity),
        "slope_at_zero": float(slope_at_zero),
        "last_applied": last_applied,
    }
