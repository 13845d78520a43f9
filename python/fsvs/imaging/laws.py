"""Control from extracted contours: the laws that need no point correspondence.

:class:`ContourLaw` (and :func:`velocity_from_contours`) runs one control step of
a method of :data:`VELOCITY_METHODS` on two contours extracted from images (the
``fsvs velocity`` and ``fsvs track`` commands).  Velocity screws ``(vx, vy, vz, wx,
wy, wz)`` of the camera in the camera frame, m/s and rad/s.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

from .._fsvs import (
    PBVS,
    CorrespondenceFreeIBVS,
    MomentsServo,
    NormalContourIBVS,
    StraightLineServo,
)

#: Methods that :class:`ContourLaw` (and ``fsvs velocity`` / ``fsvs track``) can run:
#: every law that needs no point correspondence.
VELOCITY_METHODS = (
    "correspondence-free",
    "contour-normal",
    "straight-line",
    "pbvs",
    "moments",
)
#: Laws that pair the i-th current point with the i-th desired one: an image does not
#: give that correspondence, so they are refused from images.
CORRESPONDENCE_LAWS = ("ibvs", "fourier-ibvs")


# --------------------------------------------------------------------------------------------
# A correspondence-free law for contours sampled by arc length
# --------------------------------------------------------------------------------------------

# The normal-error law and the contour normals live in the core:
# fsvs.NormalContourIBVS and fsvs.contour_normals (re-exported here).


# --------------------------------------------------------------------------------------------
# One control step from two contours (fsvs velocity / fsvs track)
# --------------------------------------------------------------------------------------------


def check_velocity_method(method: str) -> None:
    """``ValueError`` naming the usable methods unless ``method`` runs from contours."""
    if method in CORRESPONDENCE_LAWS:
        raise ValueError(
            f"method {method!r} needs the point correspondence, which images do not give; "
            f"use one of {', '.join(VELOCITY_METHODS)}"
        )
    if method not in VELOCITY_METHODS:
        raise ValueError(
            f"unknown method {method!r}; expected one of {', '.join(VELOCITY_METHODS)}"
        )


class ContourLaw:
    """One control law on extracted contours, built once for the desired contour.

    ``method`` (:data:`VELOCITY_METHODS`; none needs a point correspondence):

    * ``correspondence-free``: :class:`fsvs.CorrespondenceFreeIBVS` with
      ``subsample=True`` (the shift search, then the point law);
    * ``contour-normal``: :class:`NormalContourIBVS` (the normal error; the law the
      simulator runs from images, stable in a closed loop on arc-length samples);
    * ``straight-line``: :class:`fsvs.StraightLineServo` on the registered contour;
    * ``pbvs``: :class:`fsvs.PBVS` with the pose from the contour registration;
    * ``moments``: :class:`fsvs.MomentsServo` (image moments).

    ``depth``: the desired depth Z* (metres); the target plane is taken
    fronto-parallel at that depth in the desired view (for ``pbvs`` and the
    straight-line servo's plane).  ``model``: for the registering methods, a denser
    sampling of the desired outline to register onto (``fsvs.config.REGISTERING_METHODS``).
    The laws keep their state between calls: in a video, the registration starts
    from the last frame's homography.  :meth:`step` returns ``velocity`` (the camera
    screw, m/s and rad/s), ``shift``, ``offset`` (sub-sample, ``None`` where the law
    has none), ``score`` (the affine shift score, ``None`` for the registering and
    moment laws), ``error_rms`` (the law's feature RMS, normalized; ``None`` for
    ``pbvs``) and ``method``.
    """

    def __init__(
        self,
        desired: npt.ArrayLike,
        method: str = "correspondence-free",
        depth: float = 1.0,
        gain: float = 0.5,
        dof: Optional[Sequence[str]] = None,
        model: Optional[npt.ArrayLike] = None,
    ) -> None:
        check_velocity_method(method)
        self.method = method
        d = np.asarray(desired, dtype=np.float64)
        self._law: Any
        if method == "correspondence-free":
            self._law = CorrespondenceFreeIBVS(d, depth, gain=gain, dof=dof, subsample=True)
        elif method == "contour-normal":
            self._law = NormalContourIBVS(d, depth, gain=gain, dof=dof)
        elif method == "straight-line":
            self._law = StraightLineServo(d, depth, gain=gain, dof=dof, model=model)
        elif method == "pbvs":
            plane = (np.array([0.0, 0.0, 1.0]), float(depth))
            self._law = PBVS(gain=gain, dof=dof, plane=plane, desired=d if model is None else model)
        else:
            self._law = MomentsServo(d, depth, gain=gain, dof=dof)

    def step(self, current: npt.ArrayLike) -> dict[str, Any]:
        """One control step for the current contour (see the class docstring)."""
        law = self._law
        if self.method == "pbvs":
            velocity = law.velocity_from_contour(current)
        else:
            velocity = law.velocity(current)
        out: dict[str, Any] = {
            "method": self.method,
            "velocity": [float(v) for v in np.asarray(velocity, dtype=np.float64)],
            "shift": int(getattr(law, "shift", 0)),
            "offset": None,
            "score": None,
            "error_rms": None if self.method == "pbvs" else float(law.error_rms),
        }
        if self.method in ("correspondence-free", "contour-normal"):
            out["offset"] = float(law.offset)
            out["score"] = float(law.score)
        return out


def velocity_from_contours(
    current: npt.ArrayLike,
    desired: npt.ArrayLike,
    method: str = "correspondence-free",
    depth: float = 1.0,
    gain: float = 0.5,
    dof: Optional[Sequence[str]] = None,
) -> dict[str, Any]:
    """One control step between two extracted contours: :class:`ContourLaw` built for
    ``desired`` and stepped once on ``current`` (see it for the methods and the result).
    The correspondence is unknown; ``ibvs`` and ``fourier-ibvs``, which need it, raise a
    ``ValueError`` naming the methods that can run."""
    return ContourLaw(desired, method, depth=depth, gain=gain, dof=dof).step(current)


# --------------------------------------------------------------------------------------------
# The simulator's image sensor (features = "image")
# --------------------------------------------------------------------------------------------

#: From an image, the laws that register the current contour onto the desired one
#: (straight-line, path-following, pbvs from the contour) get both contours sampled at
#: this many times the target's N points (the law itself keeps N desired points): the
#: registration's pose error from 640x480 renders fell from 1.1 mm median / 6.3 mm max
#: at 128 points to 0.19 mm / 0.61 mm at 512 (docs/images.md).
IMAGE_REGISTRATION_FACTOR = 4
