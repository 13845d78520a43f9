"""Campaign sampling: one start per trial and the scenario of each (trial, method) run.

Trial ``i`` draws from ``numpy.random.default_rng([seed, i])`` (deterministic, the
same whatever the backend).  Start geometry, in the target frame (the target lies
in its plane z = 0 and is seen from the side of -z): the camera centre is at
``distance`` from the look-at point (the target frame origin, moved by ``offset``
in the target plane), on the ray whose angle to the target normal is ``tilt``
(azimuth uniform in [0, 360°)); its optical axis passes through the look-at point;
its orientation is the smallest rotation of the desired-like orientation (camera
axes = target axes) that turns the optical axis onto that ray, followed by a
rotation by ``inplane`` about the optical axis.  The start is given to the
simulator as ``start.cdMc = matrix_to_pose(cdMo @ inv(cMo))`` with the base
scenario's desired pose ``cdMo``.  Units: metres, degrees, pixels for the noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Optional

import numpy as np
import numpy.typing as npt

from .._fsvs import matrix_to_pose, pose_to_matrix, so3_exp
from ..config.campaign import Campaign, Range, assemble_run, shape_target
from ..config.model import Target
from ..config.schema import Pose

Array = npt.NDArray[np.float64]


#: Candidate blob seeds tried per trial with random_blob_seed (a seed whose radius is
#: not positive everywhere is skipped).
_BLOB_SEED_TRIES = 100


@dataclass(frozen=True)
class Start:
    """One trial's draw: the start pose and the per-trial parameters.

    ``cdMc`` is the start camera in the desired camera frame (pose vector, metres
    and degrees); ``seed`` the scenario's noise seed; ``target_seed`` the blob seed
    drawn with ``random_blob_seed`` (``None``: the base scenario's).
    """

    trial: int
    tilt_deg: float
    azimuth_deg: float
    inplane_deg: float
    distance_m: float
    offset_m: float
    offset_direction_deg: float
    shape: str
    pixel_sigma: float
    seed: int
    target_seed: Optional[int]
    cdMc: Pose


# --------------------------------------------------------------------------------------------
# Starts
# --------------------------------------------------------------------------------------------


def start_matrix(
    tilt_deg: float,
    azimuth_deg: float,
    inplane_deg: float,
    distance_m: float,
    offset_m: float = 0.0,
    offset_direction_deg: float = 0.0,
) -> Array:
    """``oMc``: the start camera in the target frame (4x4), see the module docstring.

    The camera centre is ``L + distance * n`` with the look-at point
    ``L = offset * (cos b, sin b, 0)`` and ``n = (sin t cos a, sin t sin a, -cos t)``
    (t tilt, a azimuth, b offset direction); the optical axis is ``-n``; the
    orientation is ``R_u(t) @ R_z(inplane)`` with ``u = (sin a, -cos a, 0)``, the
    smallest rotation taking the target z axis onto ``-n``.
    """
    t = math.radians(tilt_deg)
    a = math.radians(azimuth_deg)
    b = math.radians(offset_direction_deg)
    n = np.array([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), -math.cos(t)])
    look_at = offset_m * np.array([math.cos(b), math.sin(b), 0.0])
    tilt_rotation = so3_exp(t * np.array([math.sin(a), -math.cos(a), 0.0]))
    spin = so3_exp(np.array([0.0, 0.0, math.radians(inplane_deg)]))
    oMc = np.eye(4)
    oMc[:3, :3] = tilt_rotation @ spin
    oMc[:3, 3] = look_at + distance_m * n
    return oMc


def _uniform(rng: np.random.Generator, bounds: Range) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _blob_seed(rng: np.random.Generator, base_target: Mapping[str, Any]) -> int:
    """A blob seed whose contour can be built (radius positive everywhere)."""
    from ..config.targets import TargetError, make_target

    target = shape_target(base_target, "blob")
    size = float(target.get("size", 0.1))
    n_points = int(target.get("n_points", 100))
    seed = 0
    for _ in range(_BLOB_SEED_TRIES):
        seed = int(rng.integers(0, 2**31))
        try:
            make_target(Target(shape="blob", n_points=n_points, size=size, seed=seed))
        except TargetError:
            continue
        return seed
    return seed  # pragma: no cover - recorded as an error run


def sample_start(campaign: Campaign, trial: int) -> Start:
    """Trial ``trial``'s start, from ``numpy.random.default_rng([campaign.seed, trial])``.

    Draw order (every draw is made, whatever the ranges): tilt, azimuth, in-plane
    angle, distance, offset, offset direction, shape, pixel sigma, noise seed,
    then the blob seed (only with ``random_blob_seed`` and a blob).
    """
    rng = np.random.default_rng([campaign.seed, trial])
    tilt = _uniform(rng, campaign.tilt_deg)
    azimuth = float(rng.uniform(0.0, 360.0))
    inplane = _uniform(rng, campaign.inplane_deg)
    distance = _uniform(rng, campaign.distance_m)
    offset = _uniform(rng, campaign.offset_m)
    direction = float(rng.uniform(0.0, 360.0))
    shape = campaign.shapes[int(rng.integers(0, len(campaign.shapes)))]
    sigma = _uniform(rng, campaign.pixel_sigma)
    seed = int(rng.integers(0, 2**31))
    target_seed = None
    if campaign.random_blob_seed and shape == "blob":
        target_seed = _blob_seed(rng, campaign.base_data.get("target", {}))
    oMc = start_matrix(tilt, azimuth, inplane, distance, offset, direction)
    cdMo = pose_to_matrix(np.array(campaign.base_data["desired"]["cMo"], dtype=np.float64))
    cdMc = np.asarray(matrix_to_pose(cdMo @ oMc), dtype=np.float64)
    pose = (
        float(cdMc[0]),
        float(cdMc[1]),
        float(cdMc[2]),
        float(cdMc[3]),
        float(cdMc[4]),
        float(cdMc[5]),
    )
    return Start(
        trial=trial,
        tilt_deg=tilt,
        azimuth_deg=azimuth,
        inplane_deg=inplane,
        distance_m=distance,
        offset_m=offset,
        offset_direction_deg=direction,
        shape=shape,
        pixel_sigma=sigma,
        seed=seed,
        target_seed=target_seed,
        cdMc=pose,
    )


def sample_starts(campaign: Campaign) -> list[Start]:
    """The starts of trials ``0 .. trials - 1`` (deterministic, see :func:`sample_start`)."""
    return [sample_start(campaign, i) for i in range(campaign.trials)]


def trial_scenario_dict(campaign: Campaign, start: Start, method: str) -> dict[str, Any]:
    """The scenario mapping of one run (validate with :func:`fsvs.config.scenario_from_dict`).

    The base scenario with the overrides, ``method``, the drawn shape (target keys
    that shape does not take dropped), the start as ``start.cdMc``, the trial's
    noise seed and pixel sigma, and the name ``<campaign>-<trial>-<method>``.
    """
    return assemble_run(
        campaign.base_data,
        method,
        start.shape,
        start.cdMc,
        start.seed,
        start.pixel_sigma,
        start.target_seed,
        f"{campaign.name}-{start.trial:05d}-{method.replace(':', '-')}",
    )
