"""Geometry helpers of the simulator, the imaging and the plots (one of each formula).

Conventions (``docs/conventions.md``): poses ``cMo`` are 4x4 rigid transforms
(metres), the target lies in its plane z = 0 (object frame), image points are
normalized coordinates ``x = X/Z`` and pixels ``u = fx*x + cx, v = fy*y + cy``;
velocity screws are ``(vx, vy, vz, wx, wy, wz)`` of the camera in the camera
frame (m/s, rad/s).  Where the core (:mod:`fsvs._fsvs`) has the formula it is
the core's: the target plane is :func:`fsvs.target_plane`; :func:`to_pixels` is
the formula of :meth:`fsvs.CameraIntrinsics.normalized_to_pixels` for points that
may be non-finite.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
import numpy.typing as npt

from ._fsvs import CameraIntrinsics, se3_exp, so3_log, target_plane

Array = npt.NDArray[np.float64]


def invert_pose(matrix: npt.ArrayLike) -> Array:
    """Inverse of a rigid 4x4 transform, ``[R^T, -R^T t]`` (exact for rotations)."""
    m = np.asarray(matrix, dtype=np.float64)
    inverse = np.eye(4)
    inverse[:3, :3] = m[:3, :3].T
    inverse[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return inverse


def integrate(cMo: npt.ArrayLike, velocity: npt.ArrayLike, dt: float) -> Array:
    """One free-flying step: ``inv(se3_exp(v*dt)) @ cMo``.

    ``velocity`` is the camera screw in the camera frame (m/s, rad/s), held for
    ``dt`` seconds; the camera moves by ``se3_exp(v*dt)`` in its own frame, so the
    target seen from the new camera frame is the inverse of that motion times ``cMo``.
    """
    motion = se3_exp(np.asarray(velocity, dtype=np.float64) * float(dt))
    return invert_pose(motion) @ np.asarray(cMo, dtype=np.float64)


def saturate(velocity: npt.ArrayLike, max_velocity: Optional[tuple[float, float]]) -> Array:
    """Scale the whole screw so that ``max(|v|/vmax_lin, |w|/vmax_ang) <= 1``.

    ``max_velocity`` is ``(linear m/s, angular rad/s)``; ``None`` disables it.  The
    direction of the screw is kept.
    """
    v = np.array(velocity, dtype=np.float64)
    if max_velocity is None:
        return v
    ratio = max(
        float(np.linalg.norm(v[:3])) / max_velocity[0],
        float(np.linalg.norm(v[3:])) / max_velocity[1],
    )
    if ratio > 1.0:
        v = v / ratio
    return v


def plane_in_camera(cMo: npt.ArrayLike) -> tuple[Array, float]:
    """The target plane ``z = 0`` of ``cMo`` in the camera frame: unit normal ``n`` (3,)
    and distance ``d > 0`` (metres) with ``n . P = d``; ``1/Z = (n / d) . (x, y, 1)``.
    The core's :func:`fsvs.target_plane`."""
    plane = np.asarray(target_plane(np.asarray(cMo, dtype=np.float64)), dtype=np.float64)
    return plane[:3].copy(), float(plane[3])


def plane_side(cMo: npt.ArrayLike) -> float:
    """Which side of the target plane z = 0 the camera centre is on: the sign of its z
    in the target frame, ``-(R[:, 2] . t)`` (+1, -1, or 0 in the plane)."""
    m = np.asarray(cMo, dtype=np.float64)
    normal, distance = plane_in_camera(m)
    # target_plane turns the normal toward the camera's side (d > 0): the camera is on the
    # side of -z exactly when the normal kept the direction of the target's z axis
    return -float(np.sign(distance * float(normal @ m[:3, 2])))


def plane_depths(cMo: npt.ArrayLike, points: npt.ArrayLike) -> Array:
    """Depth Z (metres, ``(N,)``) of the target plane (z = 0 of the object frame) along
    each image ray; ``points``: normalized ``(N, 2)``, the ray of ``(x, y)`` is
    ``Z*(x, y, 1)``."""
    normal, distance = plane_in_camera(cMo)
    pts = np.asarray(points, dtype=np.float64)
    rays = np.column_stack([pts, np.ones(len(pts))])
    return np.asarray(distance / (rays @ normal), dtype=np.float64)


def to_pixels(points: npt.ArrayLike, intrinsics: CameraIntrinsics) -> Array:
    """Pixels ``(..., 2)`` of normalized image points ``(..., 2)``: ``u = fx*x + cx``,
    ``v = fy*y + cy``.

    The formula of the core's :meth:`fsvs.CameraIntrinsics.normalized_to_pixels` (the
    same numbers), which rejects non-finite points; this one maps them to non-finite
    pixels, as a diverged run's points need.
    """
    focal = np.array([intrinsics.fx, intrinsics.fy])
    centre = np.array([intrinsics.cx, intrinsics.cy])
    return np.asarray(np.asarray(points, dtype=np.float64) * focal + centre, dtype=np.float64)


def inverse_depth_plane(cMo: npt.ArrayLike) -> tuple[float, float, float]:
    """``(A, B, C)`` (1/m) with ``1/Z = A x + B y + C`` for the target plane of ``cMo``
    (the plane argument of :class:`fsvs.MomentsServo`)."""
    normal, distance = plane_in_camera(cMo)
    a, b, c = normal / distance
    return float(a), float(b), float(c)


def rms_error(current: npt.ArrayLike, desired: npt.ArrayLike) -> float:
    """``sqrt(mean over points of the squared 2D distance)`` between two (N, 2) arrays."""
    diff = np.asarray(current, dtype=np.float64) - np.asarray(desired, dtype=np.float64)
    return float(np.sqrt(np.mean(np.sum(diff * diff, axis=1))))


def segment_distance(points: npt.ArrayLike, start: npt.ArrayLike, end: npt.ArrayLike) -> Array:
    """Distance of each row of ``points`` (K, 3) to the segment ``start -> end`` (metres)."""
    p = np.asarray(points, dtype=np.float64)
    a = np.asarray(start, dtype=np.float64)
    b = np.asarray(end, dtype=np.float64)
    ab = b - a
    length2 = float(ab @ ab)
    if length2 == 0.0:
        return np.asarray(np.linalg.norm(p - a, axis=1), dtype=np.float64)
    t = np.clip((p - a) @ ab / length2, 0.0, 1.0)
    return np.asarray(np.linalg.norm(p - (a + t[:, None] * ab), axis=1), dtype=np.float64)


def polyline_distance(points: npt.ArrayLike, vertices: npt.ArrayLike) -> Array:
    """Distance (metres) of each row of ``points`` (K, 3) to the open polyline through
    ``vertices`` (V, 3), V >= 2: the smallest of the distances to its segments."""
    points = np.asarray(points, dtype=np.float64)
    vertices = np.asarray(vertices, dtype=np.float64)
    distances = [
        segment_distance(points, vertices[i], vertices[i + 1]) for i in range(len(vertices) - 1)
    ]
    return np.asarray(np.min(np.vstack(distances), axis=0), dtype=np.float64)


def about_target_normal(cdMo: npt.ArrayLike, theta: float) -> Array:
    """``cdMo @ Rz(theta)``: the target pose turned by ``theta`` (radians) about its normal
    (4x4), e.g. the goal of a symmetry twin."""
    rz = np.eye(4)
    rz[:2, :2] = [[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]]
    return np.asarray(np.asarray(cdMo, dtype=np.float64) @ rz, dtype=np.float64)


def rotation_angle_deg(matrix: Array) -> float:
    """The rotation angle (degrees) of a 4x4 pose's rotation block (``|so3_log|``)."""
    return math.degrees(float(np.linalg.norm(so3_log(matrix[:3, :3]))))


#: Most rotational symmetry orders looked for in a target (the n-fold flowers and stars).
MAX_SYMMETRY_ORDER = 64


def symmetry_twins(contour: npt.ArrayLike, tolerance: float = 1e-9) -> list[tuple[int, float]]:
    """The rotational symmetries of a planar target polygon that map its points onto its
    points: ``(k, theta)`` with ``R(theta) @ c[n] = c[(n + k) % N]`` about the centroid
    for every n (``theta`` in radians), ``(0, 0.0)`` first.  An n-fold flower sampled with
    its symmetry (N a multiple of n) has n; an asymmetric blob only the identity.
    ``tolerance`` is relative to the polygon's radius.
    """
    c = np.asarray(contour, dtype=np.float64)[:, :2]
    n = len(c)
    centred = c - c.mean(axis=0)
    radius = float(np.max(np.linalg.norm(centred, axis=1)))
    z = centred[:, 0] + 1j * centred[:, 1]
    best: list[tuple[int, float]] = [(0, 0.0)]
    for order in range(min(n, MAX_SYMMETRY_ORDER), 1, -1):
        if n % order:
            continue
        k = n // order
        rolled = np.roll(z, -k)
        rotation = np.vdot(z, rolled)  # sum conj(z) * rolled: the best rotation's phase
        if abs(rotation) == 0.0:
            continue
        unit = rotation / abs(rotation)
        if np.max(np.abs(rolled - unit * z)) <= tolerance * radius:
            theta = float(np.angle(unit))
            best = [(j * k, j * theta) for j in range(order)]
            break
    return best
