"""Invalid input to every public function and class of fsvs._fsvs.

The tables below are data: each row is (callable, args, expected exception,
substring of the message). Every call must raise exactly that ValueError
subclass (never a PyO3 PanicException, never a crash) with a message that names
the offending argument. Rows in WRONG_TYPES give an argument of the wrong Python
type: a TypeError whose message starts with the argument's name. Rows in KNOWN_BUGS
document where the core does not do so yet; they run as strict xfails so that a fix
is noticed.

Choices where docs/conventions.md is silent (documented here, not tested as errors):
* descriptors, resampling, fractional shifts and the point laws (IBVS,
  FourierIBVS, PathFollowingServo) accept collinear / zero-area point sets:
  they need points, not an enclosed area. Everything that needs an area
  (contour_area, contour_centroid, orient_contour, the shift search and the
  laws built on it) rejects them.
* interaction_matrix accepts any N >= 1 points (a single point has an
  interaction matrix); the contour functions need N >= 8.
* PathFollowingServo accepts an empty waypoint list (straight to the goal).
"""

from __future__ import annotations

import functools
import json
import subprocess
import sys
from pathlib import Path

import fsvs
import numpy as np
import pytest
from fsvs import (
    CameraError,
    ContourError,
    GeometryError,
    InteractionError,
    LawError,
    PathError,
    RegistrationError,
    RotationError,
    ShiftError,
)

ROOT = Path(__file__).resolve().parents[1]

# --------------------------------------------------------------------------
# valid inputs the rows perturb

N = 32
_t = 2 * np.pi * np.arange(N) / N
_r = 1 + 0.1 * np.cos(2 * _t) - 0.08 * np.sin(3 * _t) + 0.05 * np.cos(5 * _t)
D = np.column_stack([0.1 * _r * np.cos(_t), 0.1 * _r * np.sin(_t)])  # desired contour
C = D * 1.05 + 0.01  # current contour
NAN_PTS = D.copy()
NAN_PTS[5, 0] = np.nan
INF_PTS = D.copy()
INF_PTS[3, 1] = np.inf
HUGE_PTS = D.copy()  # finite, but 1 + y^2 overflows in the interaction matrix
HUGE_PTS[0, 1] = 1e200
FAR_PTS = np.column_stack([C[:, 0], (C[:, 1] + 0.3) * 8e307])  # finite, overflows normalizations
FEW = D[:7]
COLLINEAR = np.column_stack([np.linspace(-0.1, 0.1, N), np.linspace(-0.05, 0.05, N)])
FLAT = np.full((N, 2), 0.02)  # all points identical
PTS3 = np.zeros((N, 3))
PTS1 = np.zeros(N)
PTS_3D = np.zeros((N, 2, 2))
RAGGED = [[0.1, 0.2], [0.3]] * 8
R_OK = np.eye(3)
REFLECTION = np.diag([1.0, 1.0, -1.0])
SCALED = 2.0 * np.eye(3)
SHEAR3 = np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
T_OK = np.eye(4)
T_OK[2, 3] = 1.0
T_SCALED = 2.0 * np.eye(4)
T_LASTROW = np.eye(4)
T_LASTROW[3] = [0.0, 0.0, 1.0, 1.0]
T_REFLECT = np.diag([1.0, 1.0, -1.0, 1.0])
T_SHEAR = np.eye(4)
T_SHEAR[:3, :3] = SHEAR3
T_NAN = np.full((4, 4), np.nan)
WAYPOINTS = np.array([[[1, 0, 0, 0.05], [0, 1, 0, 0], [0, 0, 1, -0.05], [0, 0, 0, 1]]], float)
OBJ = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])
DOF5 = ["tx", "ty", "tz", "rx", "rz"]


def kw(f, **kwargs):
    """f with keyword arguments bound (a partial that keeps a readable name)."""
    p = functools.partial(f, **kwargs)
    p.__name__ = f"{getattr(f, '__name__', f)}({', '.join(kwargs)}=...)"  # type: ignore[attr-defined]
    return p


# methods of valid objects, as plain functions
def cam_pixels_to_normalized(pixels):
    return fsvs.CameraIntrinsics(800.0, 800.0, 320.0, 240.0).pixels_to_normalized(pixels)


def cam_normalized_to_pixels(points):
    return fsvs.CameraIntrinsics(800.0, 800.0, 320.0, 240.0).normalized_to_pixels(points)


def ibvs_velocity(current, depth=None, interaction="current"):
    return fsvs.IBVS(D, 1.0, interaction=interaction).velocity(current, depth)


def ibvs_set_gain(gain):
    fsvs.IBVS(D, 1.0).gain = gain


def fourier_velocity(current, depth=None, interaction="current"):
    return fsvs.FourierIBVS(D, 1.0, interaction=interaction).velocity(current, depth)


def fourier_set_weights(weights):
    fsvs.FourierIBVS(D, 1.0, frequencies=8).set_weights(weights)


def fourier_set_gain(gain):
    fsvs.FourierIBVS(D, 1.0).gain = gain


def cf_velocity(current, depth=None, interaction="current"):
    return fsvs.CorrespondenceFreeIBVS(D, 1.0, interaction=interaction).velocity(current, depth)


def cf_set_gain(gain):
    fsvs.CorrespondenceFreeIBVS(D, 1.0).gain = gain


def sl_velocity(current, dof=None, correspondence=None):
    law = fsvs.StraightLineServo(D, 1.0, dof=dof, correspondence=correspondence)
    return law.velocity(current)


def sl_set_rotation_gain(gain):
    fsvs.StraightLineServo(D, 1.0).rotation_gain = gain


def nc_velocity(current, depth=None, interaction="current"):
    return fsvs.NormalContourIBVS(D, 1.0, interaction=interaction).velocity(current, depth)


def pf_velocity(current, cdMc, correspondence=None):
    law = fsvs.PathFollowingServo(D, 1.0, WAYPOINTS, correspondence=correspondence)
    return law.velocity(current, cdMc)


def pf_weight_matrix(current, correspondence=None):
    law = fsvs.PathFollowingServo(D, 1.0, WAYPOINTS, correspondence=correspondence)
    return law.weight_matrix(current)


def pf_set_gain(gain):
    fsvs.PathFollowingServo(D, 1.0, WAYPOINTS).gain = gain


F = fsvs
IBVS, FIBVS, CFIBVS = fsvs.IBVS, fsvs.FourierIBVS, fsvs.CorrespondenceFreeIBVS
SLS, PFS = fsvs.StraightLineServo, fsvs.PathFollowingServo
NCIBVS = getattr(fsvs, "NormalContourIBVS", None)


def _points_rows(f, name="points", extra=(), few=ContourError):
    """Shape, finiteness, size and type errors of a points argument."""
    return [
        (f, (NAN_PTS, *extra), ContourError, name),
        (f, (INF_PTS, *extra), ContourError, name),
        (f, (FEW, *extra), few, name),
        (f, (PTS3, *extra), ContourError, name),
        (f, (PTS1, *extra), ContourError, name),
        (f, (PTS_3D, *extra), ContourError, name),
        (f, ("abc", *extra), ContourError, name),
        (f, (None, *extra), ContourError, name),
        (f, (RAGGED, *extra), ContourError, name),
    ]


#: Two points: too few for any law (point IBVS needs 3, contour laws 8).
TWO = D[:2]


def _law_ctor_rows(cls, few=FEW):
    """Constructor errors shared by IBVS, FourierIBVS and CorrespondenceFreeIBVS
    (``few``: a point set below the law's minimum)."""
    return [
        (cls, (NAN_PTS, 1.0), ContourError, "desired"),
        (cls, (few, 1.0), ContourError, "desired"),
        (cls, (PTS3, 1.0), ContourError, "desired"),
        (cls, (PTS_3D, 1.0), ContourError, "desired"),
        (cls, ("abc", 1.0), ContourError, "desired"),
        (cls, (None, 1.0), ContourError, "desired"),
        (cls, (D, 0.0), InteractionError, "depth"),
        (cls, (D, -1.0), InteractionError, "depth"),
        (cls, (D, np.nan), InteractionError, "depth"),
        (cls, (D, np.inf), InteractionError, "depth"),
        (cls, (D, -np.ones(N)), InteractionError, "depth"),
        (cls, (D, np.r_[np.ones(N - 1), np.nan]), InteractionError, "depth"),
        (cls, (D, np.ones(N - 3)), InteractionError, "depth"),
        (cls, (D, np.ones((N, 1))), InteractionError, "depth"),
        (cls, (D, None), InteractionError, "depth"),
        (kw(cls, gain=0.0), (D, 1.0), LawError, "gain"),
        (kw(cls, gain=-1.0), (D, 1.0), LawError, "gain"),
        (kw(cls, gain=np.nan), (D, 1.0), LawError, "gain"),
        (kw(cls, gain=np.inf), (D, 1.0), LawError, "gain"),
        (kw(cls, interaction="bogus"), (D, 1.0), LawError, "interaction"),
        (kw(cls, dof=["tx", "bogus"]), (D, 1.0), InteractionError, "degree of freedom"),
        (kw(cls, dof=["tx", "tx"]), (D, 1.0), InteractionError, "twice"),
        (kw(cls, dof=[]), (D, 1.0), InteractionError, "dof"),
        (kw(cls, dof="tx"), (D, 1.0), InteractionError, "dof"),
        (kw(cls, dof=[None]), (D, 1.0), InteractionError, "dof"),
        (kw(cls, dof=["tx", 3]), (D, 1.0), InteractionError, "dof"),
        (kw(cls, rcond=0.0), (D, 1.0), InteractionError, "rcond"),
        (kw(cls, rcond=1.0), (D, 1.0), InteractionError, "rcond"),
        (kw(cls, rcond=np.nan), (D, 1.0), InteractionError, "rcond"),
    ]


_DEPTH_28 = np.ones(N - 4)  # per-point depths of the wrong length


def _velocity_rows(f):
    return [
        (f, (NAN_PTS,), ContourError, "current"),
        (f, (INF_PTS,), ContourError, "current"),
        (f, (PTS3,), ContourError, "current"),
        (f, (PTS1,), ContourError, "current"),
        (f, ("abc",), ContourError, "current"),
        (f, (None,), ContourError, "current"),
        (f, (C, 0.0), InteractionError, "depth"),
        (f, (C, np.nan), InteractionError, "depth"),
        (f, (C, -np.ones(N)), InteractionError, "depth"),
        (f, (C, _DEPTH_28), InteractionError, "depth"),
        (f, (C, np.ones((2, N))), InteractionError, "depth"),
    ]


def _normal_contour_rows():
    """contour_normals and NormalContourIBVS (newer than this table: only if built in)."""
    if NCIBVS is None:
        return []
    return [
        *_points_rows(F.contour_normals),
        (F.contour_normals, (COLLINEAR,), ContourError, "points"),
        (F.contour_normals, (FLAT,), ContourError, "points"),
        *_law_ctor_rows(NCIBVS),
        (NCIBVS, (COLLINEAR, 1.0), ContourError, "desired"),
        (NCIBVS, (FLAT, 1.0), ContourError, "desired"),
        (kw(NCIBVS, shift_method="bogus"), (D, 1.0), ShiftError, "shift method"),
        *[row for row in _velocity_rows(nc_velocity) if not any(a is _DEPTH_28 for a in row[1])],
        (nc_velocity, (FEW,), ContourError, "current"),
        (nc_velocity, (np.ones((N, 2)),), ContourError, "current"),
    ]


BAD_INPUTS: list = [
    # --- camera
    (F.CameraIntrinsics, (0.0, 800.0, 320.0, 240.0), CameraError, "fx"),
    (F.CameraIntrinsics, (np.nan, 800.0, 320.0, 240.0), CameraError, "fx"),
    (F.CameraIntrinsics, (800.0, -1.0, 320.0, 240.0), CameraError, "fy"),
    (F.CameraIntrinsics, (800.0, np.inf, 320.0, 240.0), CameraError, "fy"),
    (F.CameraIntrinsics, (800.0, 800.0, np.inf, 240.0), CameraError, "cx"),
    (F.CameraIntrinsics, (800.0, 800.0, 320.0, np.nan), CameraError, "cy"),
    (F.CameraIntrinsics, (1e-320, 800.0, 320.0, 240.0), CameraError, "fx"),  # 1/fx overflows
    (F.CameraIntrinsics, (800.0, 5e-324, 320.0, 240.0), CameraError, "fy"),
    (cam_pixels_to_normalized, (np.full((3, 2), np.nan),), CameraError, "pixels"),
    (cam_pixels_to_normalized, (np.zeros((3, 3)),), ContourError, "pixels"),
    (cam_pixels_to_normalized, ("abc",), ContourError, "pixels"),
    (cam_normalized_to_pixels, (np.full((3, 2), np.inf),), CameraError, "points"),
    (cam_normalized_to_pixels, (np.zeros((3, 2, 2)),), ContourError, "points"),
    (cam_normalized_to_pixels, (np.full((3, 2), 1e307),), CameraError, "points"),  # overflows
    # --- descriptors and contours
    *_points_rows(F.fourier_descriptors),
    (F.inverse_fourier_descriptors, (np.zeros(5, complex),), ContourError, "descriptors"),
    (F.inverse_fourier_descriptors, (np.full(N, np.nan, complex),), ContourError, "descriptors"),
    (F.inverse_fourier_descriptors, (np.r_[np.ones(N - 1), np.inf],), ContourError, "descriptors"),
    (F.inverse_fourier_descriptors, (np.zeros((N, 2)),), ContourError, "descriptors"),
    (F.inverse_fourier_descriptors, (None,), ContourError, "descriptors"),
    (F.inverse_fourier_descriptors, ("abc",), ContourError, "descriptors"),
    *_points_rows(F.resample_contour, extra=(16,)),
    (F.resample_contour, (FLAT, 16), ContourError, "points"),
    (F.resample_contour, (D, 7), ContourError, "n"),
    (F.resample_contour, (D, 0), ContourError, "n"),
    (F.resample_contour, (D, -5), ContourError, "n"),
    (F.resample_contour, (D, "16"), ContourError, "n"),
    (F.resample_contour, (D, None), ContourError, "n"),
    (F.resample_contour, (D, 16.5), ContourError, "n"),
    (F.resample_contour, (D, 2**70), ContourError, "n"),
    (F.resample_contour, (D, 10**12), ContourError, "n"),  # was: abort (16 TB allocation)
    (F.resample_contour, (D, 2**24 + 1), ContourError, "n"),
    *_points_rows(F.contour_area),
    (F.contour_area, (COLLINEAR,), ContourError, "points"),
    (F.contour_area, (FLAT,), ContourError, "points"),
    *_points_rows(F.contour_centroid),
    (F.contour_centroid, (COLLINEAR,), ContourError, "points"),
    (F.contour_centroid, (FLAT,), ContourError, "points"),
    *_points_rows(F.orient_contour),
    (F.orient_contour, (COLLINEAR,), ContourError, "points"),
    (F.orient_contour, (FLAT,), ContourError, "points"),
    *_points_rows(F.fractional_shift, extra=(0.5,)),
    (F.fractional_shift, (D, np.nan), ContourError, "delta"),
    (F.fractional_shift, (D, np.inf), ContourError, "delta"),
    (F.fractional_shift, (D, -np.inf), ContourError, "delta"),
    # --- shift search
    *_points_rows(F.estimate_shift, name="current", extra=(D,), few=ShiftError),
    (F.estimate_shift, (FEW, FEW), ContourError, "desired"),
    (F.estimate_shift, (C, NAN_PTS), ContourError, "desired"),
    (F.estimate_shift, (C, PTS3), ContourError, "desired"),
    (F.estimate_shift, (C, "abc"), ContourError, "desired"),
    (F.estimate_shift, (C, COLLINEAR), ContourError, "desired"),
    (F.estimate_shift, (C, FLAT), ContourError, "desired"),
    (F.estimate_shift, (np.ones((N, 2)), D), ContourError, "current"),
    (F.estimate_shift, (C[:20], D), ShiftError, "current"),
    (F.estimate_shift, (C, D, "bogus"), ShiftError, "method"),
    (F.estimate_shift, (C, D, "Affine"), ShiftError, "method"),
    (kw(F.estimate_shift, tie_tolerance=1.5), (C, D), ShiftError, "tie_tolerance"),
    (kw(F.estimate_shift, tie_tolerance=-0.1), (C, D), ShiftError, "tie_tolerance"),
    (kw(F.estimate_shift, tie_tolerance=np.nan), (C, D), ShiftError, "tie_tolerance"),
    (kw(F.estimate_shift, tie_tolerance=np.inf), (C, D), ShiftError, "tie_tolerance"),
    *_points_rows(F.shift_scores, name="current", extra=(D,), few=ShiftError),
    (F.shift_scores, (C, NAN_PTS), ContourError, "desired"),
    (F.shift_scores, (C, COLLINEAR), ContourError, "desired"),
    (F.shift_scores, (np.ones((N, 2)), D), ContourError, "current"),
    (F.shift_scores, (C, D[:20]), ShiftError, "desired"),
    (F.shift_scores, (C, D, "bogus"), ShiftError, "method"),
    # --- geometry
    (F.se3_exp, (np.zeros(5),), GeometryError, "twist"),
    (F.se3_exp, (np.zeros((2, 3)),), GeometryError, "twist"),
    (F.se3_exp, ([0, 0, np.nan, 0, 0, 0],), GeometryError, "twist"),
    (F.se3_exp, ([0, 0, 0, np.inf, 0, 0],), GeometryError, "twist"),
    (F.se3_exp, ("abcdef",), GeometryError, "twist"),
    (F.se3_exp, (None,), GeometryError, "twist"),
    (F.se3_log, (T_SCALED,), GeometryError, "matrix"),
    (F.se3_log, (T_LASTROW,), GeometryError, "matrix"),
    (F.se3_log, (T_REFLECT,), GeometryError, "matrix"),
    (F.se3_log, (T_SHEAR,), GeometryError, "matrix"),
    (F.se3_log, (T_NAN,), GeometryError, "matrix"),
    (F.se3_log, (np.eye(3),), GeometryError, "matrix"),
    (F.se3_log, (None,), GeometryError, "matrix"),
    (F.so3_exp, (np.zeros(4),), GeometryError, "theta_u"),
    (F.so3_exp, ([np.inf, 0, 0],), GeometryError, "theta_u"),
    (F.so3_exp, ([0, np.nan, 0],), GeometryError, "theta_u"),
    (F.so3_exp, ("abc",), GeometryError, "theta_u"),
    (F.so3_exp, ([1e200, 0.0, 0.0],), GeometryError, "theta_u"),  # theta^2 overflowed to NaN
    (F.so3_exp, ([0.0, 1.0000001e6, 0.0],), GeometryError, "theta_u"),
    (F.se3_exp, ([0.0, 0.0, 0.0, 1e200, 0.0, 0.0],), GeometryError, "twist"),
    (F.se3_exp, ([0.0, 0.0, 0.0, 0.0, 0.0, -2e6],), GeometryError, "twist"),
    (F.pose_to_matrix, ([0.0, 0.0, 1.0, 1e200, 0.0, 0.0],), GeometryError, "pose"),
    (F.pose_to_matrix, ([0.0, 0.0, 1.0, 1e8, 0.0, 0.0],), GeometryError, "pose"),  # degrees
    (F.so3_log, (REFLECTION,), GeometryError, "rotation"),
    (F.so3_log, (SCALED,), GeometryError, "rotation"),
    (F.so3_log, (SHEAR3,), GeometryError, "rotation"),
    (F.so3_log, (np.full((3, 3), np.nan),), GeometryError, "rotation"),
    (F.so3_log, (np.eye(4),), GeometryError, "rotation"),
    (F.so3_log, (None,), GeometryError, "rotation"),
    (F.pose_to_matrix, ([0.0] * 5,), GeometryError, "pose"),
    (F.pose_to_matrix, ([0, 0, np.nan, 0, 0, 0],), GeometryError, "pose"),
    (F.pose_to_matrix, ([0, 0, 1, 0, np.inf, 0],), GeometryError, "pose"),
    (F.pose_to_matrix, ("pose",), GeometryError, "pose"),
    (F.matrix_to_pose, (T_REFLECT,), GeometryError, "matrix"),
    (F.matrix_to_pose, (T_SHEAR,), GeometryError, "matrix"),
    (F.matrix_to_pose, (T_LASTROW,), GeometryError, "matrix"),
    (F.matrix_to_pose, (T_NAN,), GeometryError, "matrix"),
    (F.matrix_to_pose, (np.eye(3),), GeometryError, "matrix"),
    (F.project_points, (T_SCALED, OBJ), GeometryError, "cMo"),
    (F.project_points, (T_SHEAR, OBJ), GeometryError, "cMo"),
    (F.project_points, (T_NAN, OBJ), GeometryError, "cMo"),
    (F.project_points, (None, OBJ), GeometryError, "cMo"),
    (F.project_points, (np.eye(3), OBJ), GeometryError, "cMo"),
    (F.project_points, (T_OK, np.zeros((3, 4))), GeometryError, "points"),
    (F.project_points, (T_OK, np.full((3, 3), np.nan)), GeometryError, "points"),
    (F.project_points, (T_OK, "abc"), GeometryError, "points"),
    (F.project_points, (np.eye(4), OBJ), GeometryError, "points"),  # Z = 0
    (F.warp_rotation, (D, SCALED), GeometryError, "rotation"),
    (F.warp_rotation, (D, REFLECTION), GeometryError, "rotation"),
    (F.warp_rotation, (D, np.full((3, 3), np.nan)), GeometryError, "rotation"),
    (F.warp_rotation, (D, np.eye(4)), GeometryError, "rotation"),
    (F.warp_rotation, (PTS3, R_OK), ContourError, "points"),
    (F.warp_rotation, ("abc", R_OK), ContourError, "points"),
    (F.warp_rotation, (NAN_PTS, R_OK), GeometryError, "points"),
    (F.estimate_homography, (C[:10], D), GeometryError, "current"),
    (F.estimate_homography, (C[:3], D[:3]), GeometryError, "correspondences"),
    (F.estimate_homography, (COLLINEAR, COLLINEAR), GeometryError, "degenerate"),
    (F.estimate_homography, (PTS3, D), ContourError, "current"),
    (F.estimate_homography, (C, PTS3), ContourError, "desired"),
    (F.estimate_homography, (NAN_PTS, D), GeometryError, "current"),
    (F.estimate_homography, (C, INF_PTS), GeometryError, "desired"),
    (F.estimate_homography, (C, D[:20]), GeometryError, "current"),
    (F.estimate_homography, (FAR_PTS, D), GeometryError, "too large"),  # was: endless SVD
    (F.estimate_homography, (C * 1e300, D), GeometryError, "homography"),
    # --- interaction
    (F.interaction_matrix, (np.zeros((0, 2)), 1.0), ContourError, "points"),
    (F.interaction_matrix, (NAN_PTS, 1.0), ContourError, "points"),
    (F.interaction_matrix, (INF_PTS, 1.0), ContourError, "points"),
    (F.interaction_matrix, (PTS3, 1.0), ContourError, "points"),
    (F.interaction_matrix, (PTS1, 1.0), ContourError, "points"),
    (F.interaction_matrix, ("abc", 1.0), ContourError, "points"),
    (F.interaction_matrix, (D, 0.0), InteractionError, "depth"),
    (F.interaction_matrix, (D, -2.0), InteractionError, "depth"),
    (F.interaction_matrix, (D, np.nan), InteractionError, "depth"),
    (F.interaction_matrix, (D, np.inf), InteractionError, "depth"),
    (F.interaction_matrix, (D, np.r_[np.ones(N - 1), 0.0]), InteractionError, "depth"),
    (F.interaction_matrix, (D, np.ones(N + 1)), InteractionError, "depth"),
    (F.interaction_matrix, (D, np.ones((N, 2))), InteractionError, "depth"),
    (F.interaction_matrix, (D, None), InteractionError, "depth"),
    (F.interaction_matrix, (D, 1e-320), InteractionError, "depth"),  # 1/Z overflows
    (F.interaction_matrix, (D, np.full(N, 5e-324)), InteractionError, "depth"),
    (F.interaction_matrix, (D, 1 + 1j), InteractionError, "depth"),
    (F.interaction_matrix, (HUGE_PTS, 1.0), InteractionError, "not finite"),  # was: inf entry
    (F.interaction_matrix, (D * 1e300, 1e-10), InteractionError, "not finite"),
    (F.pseudo_inverse, (np.full((3, 3), np.nan),), InteractionError, "not finite"),
    (F.pseudo_inverse, (np.array([[np.inf, 0.0], [0.0, 1.0]]),), InteractionError, "not finite"),
    (kw(F.pseudo_inverse, rcond=0.0), (np.eye(3),), InteractionError, "rcond"),
    (kw(F.pseudo_inverse, rcond=1.0), (np.eye(3),), InteractionError, "rcond"),
    (kw(F.pseudo_inverse, rcond=-1e-6), (np.eye(3),), InteractionError, "rcond"),
    (kw(F.pseudo_inverse, rcond=np.nan), (np.eye(3),), InteractionError, "rcond"),
    (F.pseudo_inverse, (np.ones(3),), InteractionError, "matrix"),
    (F.pseudo_inverse, (np.ones((2, 2, 2)),), InteractionError, "matrix"),
    (F.pseudo_inverse, (None,), InteractionError, "matrix"),
    (F.pseudo_inverse, ("abc",), InteractionError, "matrix"),
    # --- rotation estimation
    *_points_rows(F.estimate_rotation, name="current", extra=(D,)),
    (F.estimate_rotation, (C, NAN_PTS), ContourError, "desired"),
    (F.estimate_rotation, (C, FEW), ContourError, "desired"),
    (F.estimate_rotation, (C[:20], D), ContourError, "current"),
    (kw(F.estimate_rotation, axes="q"), (C, D), RotationError, "axes"),
    (kw(F.estimate_rotation, axes=""), (C, D), RotationError, "axes"),
    (kw(F.estimate_rotation, axes="xx"), (C, D), RotationError, "axes"),
    (kw(F.estimate_rotation, model="bogus"), (C, D), RotationError, "model"),
    (kw(F.estimate_rotation, frequencies=0), (C, D), RotationError, "frequencies"),
    (kw(F.estimate_rotation, frequencies=N), (C, D), RotationError, "frequencies"),
    (kw(F.estimate_rotation, frequencies=1000), (C, D), RotationError, "frequencies"),
    (kw(F.estimate_rotation, frequencies=-1), (C, D), RotationError, "frequencies"),
    (kw(F.estimate_rotation, max_iterations=0), (C, D), RotationError, "max_iterations"),
    (kw(F.estimate_rotation, tolerance_deg=np.nan), (C, D), RotationError, "tolerance_deg"),
    (kw(F.estimate_rotation, tolerance_deg=-1.0), (C, D), RotationError, "tolerance_deg"),
    (kw(F.estimate_rotation, tolerance_deg=0.0), (C, D), RotationError, "tolerance_deg"),
    (kw(F.estimate_rotation, tolerance_deg=np.inf), (C, D), RotationError, "tolerance_deg"),
    (kw(F.estimate_rotation, max_iterations=-1), (C, D), RotationError, "max_iterations"),
    (F.estimate_rotation, (C, COLLINEAR), ContourError, "desired"),
    (F.estimate_rotation, (C, FLAT), ContourError, "desired"),
    (F.estimate_rotation, (COLLINEAR, D), ContourError, "current"),
    (kw(F.estimate_rotation, initial=np.full((3, 3), np.nan)), (C, D), GeometryError, "initial"),
    (kw(F.estimate_rotation, initial=SCALED), (C, D), GeometryError, "initial"),
    (kw(F.estimate_rotation, initial=REFLECTION), (C, D), GeometryError, "initial"),
    (kw(F.estimate_rotation, initial=np.eye(4)), (C, D), GeometryError, "initial"),
    (kw(F.taylor_warp, order=3), (D, [0.0, 0.0, 0.0]), RotationError, "order"),
    (kw(F.taylor_warp, order=0), (D, [0.0, 0.0, 0.0]), RotationError, "order"),
    (F.taylor_warp, (D, [np.nan, 0.0, 0.0]), GeometryError, "theta_u"),
    (F.taylor_warp, (D, [0.0, 0.0]), GeometryError, "theta_u"),
    (F.taylor_warp, (PTS3, [0.0, 0.0, 0.0]), ContourError, "points"),
    (F.taylor_warp, (NAN_PTS, [0.1, 0.0, 0.0]), GeometryError, "points"),  # as warp_rotation
    (F.taylor_warp, (D, [1e200, 0.0, 0.0]), GeometryError, "theta_u"),
    (kw(F.taylor_warp, order=-1), (D, [0.0, 0.0, 0.0]), RotationError, "order"),
    # --- IBVS
    *_law_ctor_rows(IBVS, few=TWO),
    *_velocity_rows(ibvs_velocity),
    (ibvs_velocity, (C[:20],), ContourError, "current"),
    (ibvs_velocity, (FEW,), ContourError, "current"),
    (ibvs_set_gain, (-1.0,), LawError, "gain"),
    (ibvs_set_gain, (np.nan,), LawError, "gain"),
    (ibvs_set_gain, (0.0,), LawError, "gain"),
    # --- Fourier IBVS
    *_law_ctor_rows(FIBVS),
    (kw(FIBVS, frequencies=0), (D, 1.0), LawError, "frequencies"),
    (kw(FIBVS, frequencies=N + 1), (D, 1.0), LawError, "frequencies"),
    (kw(FIBVS, frequencies=-1), (D, 1.0), LawError, "frequencies"),
    (kw(FIBVS, frequencies=2.5), (D, 1.0), LawError, "frequencies"),
    (kw(FIBVS, frequencies="8"), (D, 1.0), LawError, "frequencies"),
    (kw(FIBVS, weights=np.ones(5)), (D, 1.0), LawError, "weights"),
    (kw(FIBVS, weights=np.ones(N + 1)), (D, 1.0), LawError, "weights"),
    (kw(FIBVS, frequencies=4, weights=np.ones(N)), (D, 1.0), LawError, "weights"),
    (kw(FIBVS, weights=np.r_[np.nan, np.ones(N - 1)]), (D, 1.0), LawError, "weights"),
    (kw(FIBVS, weights=np.r_[np.ones(2 * N - 1), np.inf]), (D, 1.0), LawError, "weights"),
    (kw(FIBVS, weights=np.ones((N, 1))), (D, 1.0), LawError, "weights"),
    (kw(FIBVS, weights="abc"), (D, 1.0), LawError, "weights"),
    (kw(FIBVS, weights=np.full(2 * N, np.inf)), (D, 1.0), LawError, "weights"),
    (kw(FIBVS, frequencies=2**70), (D, 1.0), LawError, "frequencies"),
    *_velocity_rows(fourier_velocity),
    (fourier_velocity, (C[:20],), ContourError, "current"),
    (fourier_set_weights, (np.ones(3),), LawError, "weights"),
    (fourier_set_weights, (np.full(8, np.nan),), LawError, "weights"),
    (fourier_set_weights, (np.ones((8, 2)),), LawError, "weights"),
    (fourier_set_gain, (np.inf,), LawError, "gain"),
    # --- correspondence-free IBVS
    *_law_ctor_rows(CFIBVS),
    (CFIBVS, (COLLINEAR, 1.0), ContourError, "desired"),
    (CFIBVS, (FLAT, 1.0), ContourError, "desired"),
    (kw(CFIBVS, shift_method="bogus"), (D, 1.0), ShiftError, "shift method"),
    *_velocity_rows(cf_velocity),
    (cf_velocity, (FEW,), ContourError, "current"),
    (cf_velocity, (np.ones((N, 2)),), ContourError, "current"),
    (cf_velocity, (C[:20], np.ones(20)), LawError, "depth"),
    (cf_set_gain, (-0.5,), LawError, "gain"),
    # --- normal-contour IBVS (correspondence-free, normal error components)
    *_normal_contour_rows(),
    # --- straight-line servo
    (SLS, (NAN_PTS, 1.0), ContourError, "desired"),
    (SLS, (FEW, 1.0), ContourError, "desired"),
    (SLS, (PTS3, 1.0), ContourError, "desired"),
    (SLS, ("abc", 1.0), ContourError, "desired"),
    (SLS, (COLLINEAR, 1.0), ContourError, "desired"),
    (SLS, (FLAT, 1.0), ContourError, "desired"),
    (SLS, (D, 0.0), InteractionError, "depth"),
    (SLS, (D, np.nan), InteractionError, "depth"),
    (SLS, (D, np.ones(3)), InteractionError, "depth"),
    (kw(SLS, gain=-1.0), (D, 1.0), LawError, "gain"),
    (kw(SLS, gain=np.nan), (D, 1.0), LawError, "gain"),
    (kw(SLS, rotation_gain=0.0), (D, 1.0), LawError, "rotation_gain"),
    (kw(SLS, rotation_gain=np.inf), (D, 1.0), LawError, "rotation_gain"),
    (kw(SLS, estimator="bogus"), (D, 1.0), LawError, "estimator"),
    (kw(SLS, shift_method="bogus"), (D, 1.0), ShiftError, "shift method"),
    (kw(SLS, dof=["tx", "tx"]), (D, 1.0), InteractionError, "twice"),
    (kw(SLS, dof=["yaw"]), (D, 1.0), InteractionError, "degree of freedom"),
    (kw(SLS, dof="tx"), (D, 1.0), InteractionError, "dof"),
    (kw(SLS, frequencies=-1), (D, 1.0), LawError, "frequencies"),
    (kw(SLS, frequencies=2**70), (D, 1.0), LawError, "frequencies"),
    (kw(SLS, frequencies=0, estimator="fourier"), (D, 1.0), RotationError, "frequencies"),
    (kw(SLS, frequencies=N, estimator="fourier"), (D, 1.0), RotationError, "frequencies"),
    (kw(SLS, frequencies=1000), (D, 1.0), RotationError, "frequencies"),
    (kw(SLS, rotation_gain=np.nan), (D, 1.0), LawError, "rotation_gain"),
    (kw(SLS, dof=[]), (D, 1.0), InteractionError, "dof"),
    (SLS, (D, -np.ones(N)), InteractionError, "depth"),
    (sl_velocity, (NAN_PTS,), ContourError, "current"),
    (sl_velocity, (INF_PTS,), ContourError, "current"),
    # another length: refused with a given correspondence, registered otherwise
    (kw(sl_velocity, correspondence="given"), (C[:20],), ContourError, "current"),
    (kw(sl_velocity, correspondence="shift"), (C[:20],), ContourError, "current"),
    (sl_velocity, (C[:7],), ContourError, "current"),
    (kw(SLS, correspondence="true"), (D, 1.0), LawError, "correspondence"),
    (kw(SLS, correspondence="given", shift_method="affine"), (D, 1.0), LawError, "shift_method"),
    (kw(SLS, shift_method="bogus"), (D, 1.0), ShiftError, "bogus"),
    (sl_velocity, (PTS3,), ContourError, "current"),
    (sl_velocity, (None,), ContourError, "current"),
    (kw(sl_velocity, dof=DOF5), (NAN_PTS,), ContourError, "current"),
    # was: hung in nalgebra's SVD
    (kw(sl_velocity, correspondence="given"), (FAR_PTS,), GeometryError, "too large"),
    (sl_velocity, (FAR_PTS,), ContourError, "too large"),
    (sl_set_rotation_gain, (-1.0,), LawError, "rotation_gain"),
    # --- path following
    (PFS, (NAN_PTS, 1.0, WAYPOINTS), ContourError, "desired"),
    (PFS, (FEW, 1.0, WAYPOINTS), ContourError, "desired"),
    (PFS, (PTS3, 1.0, WAYPOINTS), ContourError, "desired"),
    (PFS, (D, 0.0, WAYPOINTS), InteractionError, "depth"),
    (PFS, (D, np.ones(2), WAYPOINTS), InteractionError, "depth"),
    (PFS, (D, 1.0, np.zeros((2, 3, 3))), GeometryError, "waypoints"),
    (PFS, (D, 1.0, np.zeros((2, 6))), GeometryError, "waypoints"),
    (PFS, (D, 1.0, np.full((1, 4, 4), np.nan)), GeometryError, "waypoints"),
    (PFS, (D, 1.0, T_SCALED[None]), GeometryError, "waypoints"),
    (PFS, (D, 1.0, T_LASTROW[None]), GeometryError, "waypoints"),
    (PFS, (D, 1.0, np.stack([T_OK, T_REFLECT])), GeometryError, "waypoints"),
    (PFS, (D, 1.0, None), GeometryError, "waypoints"),
    (PFS, (D, 1.0, "abc"), GeometryError, "waypoints"),
    (kw(PFS, gain=0.0), (D, 1.0, WAYPOINTS), LawError, "gain"),
    (kw(PFS, gain=np.nan), (D, 1.0, WAYPOINTS), LawError, "gain"),
    (kw(PFS, reach_tolerance_m=0.0), (D, 1.0, WAYPOINTS), PathError, "reach_tolerance_m"),
    (kw(PFS, reach_tolerance_m=np.nan), (D, 1.0, WAYPOINTS), PathError, "reach_tolerance_m"),
    (kw(PFS, reach_tolerance_deg=-1.0), (D, 1.0, WAYPOINTS), PathError, "reach_tolerance_deg"),
    (kw(PFS, reach_tolerance_deg=np.inf), (D, 1.0, WAYPOINTS), PathError, "reach_tolerance_deg"),
    (kw(PFS, regularization=-1.0), (D, 1.0, WAYPOINTS), PathError, "regularization"),
    (kw(PFS, regularization=np.nan), (D, 1.0, WAYPOINTS), PathError, "regularization"),
    (kw(PFS, weight_bounds=(2.0, 3.0)), (D, 1.0, WAYPOINTS), PathError, "weight_bounds"),
    (kw(PFS, weight_bounds=(0.0, 0.5)), (D, 1.0, WAYPOINTS), PathError, "weight_bounds"),
    (kw(PFS, weight_bounds=(np.nan, 3.0)), (D, 1.0, WAYPOINTS), PathError, "weight_bounds"),
    (kw(PFS, weight_bounds=(1.0, np.nan)), (D, 1.0, WAYPOINTS), PathError, "weight_bounds"),
    (PFS, (D, np.full(N, np.nan), WAYPOINTS), InteractionError, "depth"),
    (kw(PFS, rcond=0.0), (D, 1.0, WAYPOINTS), InteractionError, "rcond"),
    (pf_velocity, (C, T_SCALED), GeometryError, "cdMc"),
    (pf_velocity, (C, T_SHEAR), GeometryError, "cdMc"),
    (pf_velocity, (C, T_NAN), GeometryError, "cdMc"),
    (pf_velocity, (C, np.eye(3)), GeometryError, "cdMc"),
    (pf_velocity, (C, T_REFLECT), GeometryError, "cdMc"),
    (pf_velocity, (C, T_LASTROW), GeometryError, "cdMc"),
    (pf_velocity, (FEW, T_OK), ContourError, "current"),
    (pf_velocity, (C, "abc"), GeometryError, "cdMc"),
    (pf_velocity, (NAN_PTS, T_OK), ContourError, "current"),
    (kw(pf_velocity, correspondence="given"), (C[:10], T_OK), ContourError, "current"),
    (pf_velocity, (C[:7], T_OK), ContourError, "current"),
    (kw(pf_velocity, correspondence="bogus"), (C, T_OK), LawError, "correspondence"),
    (pf_velocity, (PTS3, T_OK), ContourError, "current"),
    (pf_velocity, ("abc", T_OK), ContourError, "current"),
    (pf_weight_matrix, (NAN_PTS,), ContourError, "current"),
    (kw(pf_weight_matrix, correspondence="given"), (C[:10],), ContourError, "current"),
    (pf_set_gain, (-1.0,), LawError, "gain"),
]


# The baselines (PBVS, image moments) and the adaptive gain.
MomentError = fsvs.MomentError
RECT = np.array([[-0.2, -0.1], [0.2, -0.1], [0.2, 0.1], [-0.2, 0.1]])  # centrally symmetric
_RING = 0.1 * np.exp(2j * np.pi * np.arange(16) / 16)
RING = np.column_stack([_RING.real, _RING.imag])  # a regular 16-gon: no orientation


def mom_velocity(current, plane=None, interaction="mean"):
    return fsvs.MomentsServo(D, 1.0, interaction=interaction).velocity(current, plane)


def mom_set_gain(gain):
    fsvs.MomentsServo(D, 1.0).gain = gain


def pbvs_velocity(cdMc):
    return fsvs.PBVS().velocity(cdMc)


def pbvs_from_points(current, desired):
    return fsvs.PBVS(plane=([0.0, 0.0, 1.0], 1.0)).velocity_from_points(current, desired)


def ibvs_adaptive(schedule_args):
    return fsvs.IBVS(D, 1.0, adaptive_gain=fsvs.AdaptiveGain(*schedule_args))


BAD_INPUTS += [
    (F.polygon_moments, (NAN_PTS,), MomentError, "points"),
    (F.polygon_moments, (INF_PTS,), MomentError, "points"),
    (F.polygon_moments, (D[:2],), MomentError, "at least 3"),
    (F.polygon_moments, (COLLINEAR,), MomentError, "no area"),
    (F.polygon_moments, (D, 9), MomentError, "order"),
    (F.polygon_moments, (FAR_PTS,), MomentError, "representable"),
    (F.polygon_moments, (PTS3,), ContourError, "points"),
    (F.moment_features, (D, 0.0, 1.0), MomentError, "desired_area"),
    (F.moment_features, (D, np.nan, 1.0), MomentError, "desired_area"),
    (F.moment_features, (D, 0.03, -1.0), MomentError, "depth"),
    (F.moment_features, (D, 0.03, 1.0, (np.nan, 0.0, 1.0)), MomentError, "plane"),
    (F.moment_features, (D, 0.03, 1.0, (0.0, 0.0, -1.0)), MomentError, "plane"),
    (F.moment_features, (RING, 0.04, 1.0), MomentError, "no orientation"),
    (F.moment_features, (RECT, 0.08, 1.0, None, ("r1", "r2")), MomentError, "vanishes"),
    (F.moment_features, (D, 0.03, 1.0, None, None, 7), MomentError, "alpha_frequency"),
    (F.moment_features, (D, 0.03, 1.0, None, None, 0), MomentError, "alpha_frequency"),
    (F.moment_features, (D, 0.03, 1.0, None, ("r1", "r1")), MomentError, "invariants"),
    (F.moment_features, (D, 0.03, 1.0, None, ("r1", "zz")), MomentError, "invariants"),
    (F.moment_features, (D * 1e-160, 0.03, 1.0), MomentError, "representable"),
    (F.MomentsServo, (NAN_PTS, 1.0), MomentError, "points"),
    (F.MomentsServo, (RING, 1.0), MomentError, "no orientation"),
    (F.MomentsServo, (D, 0.0), MomentError, "depth"),
    (F.MomentsServo, (D, np.inf), MomentError, "depth"),
    (kw(F.MomentsServo, gain=0.0), (D, 1.0), LawError, "gain"),
    (kw(F.MomentsServo, interaction="avg"), (D, 1.0), LawError, "interaction"),
    (kw(F.MomentsServo, dof=["tx", "yaw"]), (D, 1.0), InteractionError, "yaw"),
    (kw(F.MomentsServo, rcond=2.0), (D, 1.0), InteractionError, "rcond"),
    (kw(F.MomentsServo, desired_plane=(0.0, 0.0, -1.0)), (D, 1.0), MomentError, "plane"),
    (kw(F.MomentsServo, invariants=("r1", "xx")), (D, 1.0), MomentError, "invariants"),
    (mom_velocity, (NAN_PTS, (0.0, 0.0, 1.0)), MomentError, "points"),
    (mom_velocity, (C, None), LawError, "plane"),
    (mom_velocity, (C, (0.0, np.inf, 1.0)), MomentError, "plane"),
    (mom_velocity, (RING, (0.0, 0.0, 1.0)), MomentError, "vanishes"),
    (mom_velocity, (PTS3, (0.0, 0.0, 1.0)), ContourError, "current"),
    (mom_set_gain, (-1.0,), LawError, "gain"),
    (F.PBVS, (0.0,), LawError, "gain"),
    (kw(F.PBVS, plane=([0.0, 0.0, 0.0], 1.0)), (), GeometryError, "plane"),
    (kw(F.PBVS, plane=([0.0, 0.0, 1.0], -1.0)), (), GeometryError, "plane"),
    (kw(F.PBVS, plane=([0.0, 0.0], 1.0)), (), GeometryError, "plane normal"),
    (kw(F.PBVS, dof=[]), (), InteractionError, "dof"),
    (pbvs_velocity, (T_NAN,), GeometryError, "cdMc"),
    (pbvs_velocity, (T_SCALED,), GeometryError, "cdMc"),
    (pbvs_velocity, (np.eye(3),), GeometryError, "cdMc"),
    (pbvs_from_points, (C[:3], D[:3]), GeometryError, "4 correspondences"),
    (pbvs_from_points, (C[:10], D), GeometryError, "current"),
    (pbvs_from_points, (NAN_PTS, D), GeometryError, "current"),
    (pbvs_from_points, (COLLINEAR, COLLINEAR), GeometryError, "degenerate"),
    (F.AdaptiveGain, (0.0, 0.5, 1.0), LawError, "at_zero"),
    (F.AdaptiveGain, (0.1, np.nan, 1.0), LawError, "at_infinity"),
    (F.AdaptiveGain, (0.1, 0.5, -1.0), LawError, "slope_at_zero"),
    (F.AdaptiveGain, (0.1, 0.5, np.inf), LawError, "slope_at_zero"),
    (ibvs_adaptive, ((0.1, -0.5, 1.0),), LawError, "at_infinity"),
]


# Rows where the current core does not raise the documented error. Each is
# (callable, args, expected exception(s), substring, what happens instead).
# A tuple of exceptions means either class is acceptable once fixed. They run as
# strict xfails: a fix shows up as XPASS(strict), and the row then moves up into
# BAD_INPUTS. None is open now (the PYTYPE group and the normal-contour depth count
# were fixed for issue 17; see WRONG_TYPES).
# Registration and pose without correspondences.
PLANE = [0.0, 0.0, 1.0, 1.0]


def reg_desired(desired):
    return fsvs.register_contours(C, desired)


def reg_register(current):
    return fsvs.ContourRegistration(D).register(current)


def reg_pose(current, plane):
    return fsvs.ContourRegistration(D).pose(current, plane)


BAD_INPUTS += [
    *_points_rows(F.register_contours, "current", extra=(D,)),
    *_points_rows(reg_desired, "desired"),
    (F.register_contours, (COLLINEAR, D), ContourError, "current"),
    (F.register_contours, (FLAT, D), ContourError, "current"),
    (F.register_contours, (C, COLLINEAR), ContourError, "desired"),
    (F.register_contours, (C, FLAT), ContourError, "desired"),
    (F.register_contours, (FAR_PTS, D), ContourError, "current"),
    (kw(F.register_contours, candidates=0), (C, D), RegistrationError, "candidates"),
    (kw(F.register_contours, candidates=9), (C, D), RegistrationError, "candidates"),
    (kw(F.register_contours, candidates=-1), (C, D), RegistrationError, "candidates"),
    (kw(F.register_contours, candidates=True), (C, D), RegistrationError, "candidates"),
    (kw(F.register_contours, candidates=2.5), (C, D), RegistrationError, "candidates"),
    (kw(F.register_contours, max_iterations=0), (C, D), RegistrationError, "max_iterations"),
    (kw(F.register_contours, max_iterations=10**6), (C, D), RegistrationError, "max_iterations"),
    (kw(F.register_contours, tolerance=np.nan), (C, D), RegistrationError, "tolerance"),
    (kw(F.register_contours, tolerance=-1.0), (C, D), RegistrationError, "tolerance"),
    (kw(F.register_contours, tie_tolerance=1.5), (C, D), RegistrationError, "tie_tolerance"),
    (kw(F.register_contours, tie_tolerance=np.nan), (C, D), RegistrationError, "tie_tolerance"),
    (F.ContourRegistration, (NAN_PTS,), ContourError, "desired"),
    (F.ContourRegistration, (FLAT,), ContourError, "desired"),
    (F.ContourRegistration, (FEW,), ContourError, "desired"),
    (kw(F.ContourRegistration, candidates=0), (D,), RegistrationError, "candidates"),
    *_points_rows(reg_register, "current"),
    (reg_register, (FLAT,), ContourError, "current"),
    (reg_pose, (C, [0.0, 0.0, 1.0]), GeometryError, "desired_plane"),
    (reg_pose, (C, "abc"), GeometryError, "desired_plane"),
    (reg_pose, (C, [0.0, 0.0, 0.0, 1.0]), GeometryError, "desired_plane"),
    (reg_pose, (NAN_PTS, PLANE), ContourError, "current"),
    (F.contour_pose, (NAN_PTS, D, PLANE), ContourError, "current"),
    (F.contour_pose, (C, FLAT, PLANE), ContourError, "desired"),
    (F.contour_pose, (C, D, [0.0, 0.0, 1.0]), GeometryError, "desired_plane"),
    (F.contour_pose, (C, D, [0.0, 0.0, 1.0, 0.0]), GeometryError, "desired_plane"),
    (F.contour_pose, (C, D, [0.0, 0.0, 1.0, -1.0]), GeometryError, "desired_plane"),
    (F.contour_pose, (C, D, [0.0, 0.0, 0.0, 1.0]), GeometryError, "desired_plane"),
    (F.contour_pose, (C, D, [np.nan, 0.0, 1.0, 1.0]), GeometryError, "desired_plane"),
    (F.contour_pose, (C, D, [0.0, 0.0, 1.0, np.inf]), GeometryError, "desired_plane"),
    (kw(F.contour_pose, candidates=0), (C, D, PLANE), RegistrationError, "candidates"),
    (
        F.decompose_homography,
        (np.full((3, 3), np.nan), [0, 0, 1], 1.0),
        GeometryError,
        "homography",
    ),
    (F.decompose_homography, (np.eye(2), [0, 0, 1], 1.0), GeometryError, "homography"),
    (F.decompose_homography, (np.zeros((3, 3)), [0, 0, 1], 1.0), GeometryError, "rank"),
    (F.decompose_homography, (np.eye(3), [0, 0, 0], 1.0), GeometryError, "normal"),
    (F.decompose_homography, (np.eye(3), [0, 1], 1.0), GeometryError, "normal"),
    (F.decompose_homography, (np.eye(3), [np.nan, 0, 1], 1.0), GeometryError, "normal"),
    (F.decompose_homography, (np.eye(3), [0, 0, 1], -1.0), GeometryError, "distance"),
    (F.decompose_homography, (np.eye(3), [0, 0, 1], np.nan), GeometryError, "distance"),
    (F.target_plane, (T_NAN,), GeometryError, "cMo"),
    (F.target_plane, (np.eye(3),), GeometryError, "cMo"),
    (F.target_plane, (T_SCALED,), GeometryError, "cMo"),
    (F.target_plane, (T_LASTROW,), GeometryError, "cMo"),
    (F.target_plane, (np.eye(4),), GeometryError, "cMo"),  # camera in the target plane
]

# --- images: extraction, rendering, distortion (every row an ImageError subclass)
IMG = np.full((40, 40), 200, np.uint8)
IMG[10:30, 12:28] = 50
TRI = np.array([[5.0, 5.0], [30.0, 8.0], [15.0, 25.0]])
CAM = fsvs.CameraIntrinsics(600.0, 600.0, 320.0, 240.0)
SQUARE = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
DRAWS3 = np.zeros((3, 3), np.float32)


def render_polygons(polygons, width=40, height=30, **options):
    return fsvs.render_polygons(polygons, width, height, **options)


BAD_INPUTS += [
    (F.contour_outline, (np.zeros((0, 0), np.uint8),), F.ImageError, "image"),
    (F.contour_outline, (np.zeros((2, 40), np.uint8),), F.ImageError, "3x3"),
    (F.contour_outline, (np.zeros((4, 4, 4), np.uint8),), F.ImageError, "image"),
    (F.contour_outline, (np.zeros((40, 40), np.int64),), F.ImageError, "uint8"),
    (F.contour_outline, (np.zeros((40, 40), np.float64),), F.ImageError, "float32"),
    (F.contour_outline, ("abc",), F.ImageError, "image"),
    (F.contour_outline, (None,), F.ImageError, "image"),
    (F.contour_outline, (np.full((40, 40), np.nan, np.float32),), F.ImageError, "finite"),
    (F.contour_outline, (np.full((40, 40), 9, np.uint8),), F.NoContourError, "contrast"),
    (kw(F.contour_outline, min_area=1e6), (IMG,), F.NoContourError, "region"),
    (kw(F.contour_outline, polarity="x"), (IMG,), F.ImageError, "polarity"),
    (kw(F.contour_outline, method="x"), (IMG,), F.ImageError, "method"),
    (kw(F.contour_outline, smooth_sigma=-1.0), (IMG,), F.ImageError, "smooth_sigma"),
    (kw(F.contour_outline, smooth_sigma=np.inf), (IMG,), F.ImageError, "smooth_sigma"),
    (kw(F.contour_outline, contour_sigma=np.nan), (IMG,), F.ImageError, "contour_sigma"),
    (kw(F.contour_outline, spacing=0.0), (IMG,), F.ImageError, "spacing"),
    (kw(F.contour_outline, spacing=np.nan), (IMG,), F.ImageError, "spacing"),
    (kw(F.contour_outline, min_area=-1.0), (IMG,), F.ImageError, "min_area"),
    (kw(F.contour_outline, min_contrast=np.nan), (IMG,), F.ImageError, "min_contrast"),
    (kw(F.contour_outline, ambiguity=-0.5), (IMG,), F.ImageError, "ambiguity"),
    (kw(F.contour_outline, level=np.nan), (IMG,), F.ImageError, "level"),
    (kw(F.contour_outline, levels=(np.nan, 1.0)), (IMG,), F.ImageError, "levels"),
    (render_polygons, (TRI[:2],), F.RenderError, "polygons"),
    (render_polygons, ([TRI, TRI[:2]],), F.RenderError, "polygon 1"),
    (render_polygons, (np.full((3, 2), np.nan),), F.RenderError, "not finite"),
    (render_polygons, (TRI * 1e6,), F.RenderError, "pixels away"),
    (render_polygons, ("abc",), F.RenderError, "polygons"),
    (render_polygons, (None,), F.RenderError, "polygons"),
    (render_polygons, (TRI, 0, 30), F.RenderError, "size"),
    (render_polygons, (TRI, -1, 30), F.RenderError, "size"),
    (render_polygons, (TRI, 2.5, 30), F.RenderError, "width"),
    (render_polygons, (TRI, True, 30), F.RenderError, "width"),
    (render_polygons, (TRI, 40, None), F.RenderError, "height"),
    (render_polygons, (TRI, 1 << 20, 1 << 20), F.RenderError, "at most"),
    (kw(render_polygons, blur_sigma=-1.0), (TRI,), F.RenderError, "blur_sigma"),
    (kw(render_polygons, blur_sigma=1e9), (TRI,), F.RenderError, "blur_sigma"),
    (kw(render_polygons, foreground=np.nan), (TRI,), F.RenderError, "foreground"),
    (kw(render_polygons, background=np.inf), (TRI,), F.RenderError, "background"),
    (kw(render_polygons, noise=-1.0), (TRI,), F.RenderError, "noise"),
    (kw(render_polygons, noise=np.nan), (TRI,), F.RenderError, "noise"),
    (kw(render_polygons, noise=1.0), (TRI,), F.RenderError, "draws"),
    (kw(render_polygons, noise=1.0, draws=DRAWS3), (TRI,), F.RenderError, "draws"),
    (F.distorted_pixels, (SQUARE, CAM, [0.1, 0.2, 0.3]), F.RenderError, "coefficients"),
    (F.distorted_pixels, (SQUARE, CAM, [0.1] * 6), F.RenderError, "coefficients"),
    (F.distorted_pixels, (SQUARE, CAM, [0.1, 0.2, np.nan, 0.0]), F.RenderError, "coefficients"),
    (F.distorted_pixels, (SQUARE, CAM, "abc"), F.RenderError, "coefficients"),
    (F.distorted_pixels, (SQUARE[:2], CAM, [0.0] * 4), F.RenderError, "points"),
    (F.distorted_pixels, (np.full((4, 2), np.nan), CAM, [0.0] * 4), F.RenderError, "points"),
    (F.distorted_pixels, ("abc", CAM, [0.0] * 4), F.RenderError, "points"),
    (F.distorted_pixels, (SQUARE * 1e200, CAM, [0.0] * 4), F.RenderError, "points"),
    (F.distorted_pixels, (SQUARE, CAM, [0.0] * 4, 0.0), F.RenderError, "max_step"),
    (F.distorted_pixels, (SQUARE, CAM, [0.0] * 4, np.nan), F.RenderError, "max_step"),
    (F.distorted_pixels, (SQUARE, CAM, [0.0] * 4, 1e-6), F.RenderError, "max_step"),
    (F.distorted_pixels, (SQUARE * 1e4, CAM, [0.0] * 4, 0.01), F.RenderError, "vertices"),
]

# Constant and collinear current contours have no correspondence to find: the
# shift search and the correspondence-free law reject them (they were accepted
# before the fix of the shift search's degeneracy check).
BAD_INPUTS += [
    (F.estimate_shift, (COLLINEAR, D), ContourError, "current"),
    (F.shift_scores, (COLLINEAR, D), ContourError, "current"),
    (F.estimate_shift, (FLAT, D), ContourError, "current"),
    (F.shift_scores, (FLAT, D), ContourError, "current"),
    (cf_velocity, (FLAT,), ContourError, "current"),
    (cf_velocity, (COLLINEAR,), ContourError, "current"),
]

# Resolved PYTYPE rows (issue 17). A scalar argument of the wrong Python *type*
# (``gain=None``, ``method=None``, ``refine="yes"``, a bool among a plane's numbers)
# is a ``TypeError`` whose message starts with the argument's name (and whose
# ``parameter`` attribute is it): the Python norm for a wrong type (``float(None)``,
# ``math.sqrt("x")``), what ``gain=True`` already raised, and not something a caller
# that catches ``ValueError`` (``FsvsError``) to handle bad *data* should swallow.
# A value of the right type that is wrong (a 3-tuple of weight bounds) stays an
# ``FsvsError``. The reasoning is in docs/reliability.md, "The Python API (issue 17)".
WRONG_TYPES: list = [
    (F.fractional_shift, (D, None), "delta"),
    (F.estimate_shift, (C, D, None), "method"),
    (F.shift_scores, (C, D, None), "method"),
    (kw(F.estimate_shift, refine="yes"), (C, D), "refine"),
    (kw(F.estimate_rotation, axes=None), (C, D), "axes"),
    (kw(F.estimate_rotation, model=1), (C, D), "model"),
    (kw(IBVS, gain=None), (D, 1.0), "gain"),
    (kw(IBVS, gain="0.5"), (D, 1.0), "gain"),
    (kw(IBVS, interaction=None), (D, 1.0), "interaction"),
    (kw(CFIBVS, subsample=None), (D, 1.0), "subsample"),
    (kw(CFIBVS, shift_method=3), (D, 1.0), "shift_method"),
    (kw(PFS, weight_bounds="ab"), (D, 1.0, WAYPOINTS), "weight_bounds"),
    (kw(PFS, correspondence=1), (D, 1.0, WAYPOINTS), "correspondence"),
    (F.CameraIntrinsics, ("800", 800.0, 320.0, 240.0), "fx"),
    (F.CameraIntrinsics, (True, 800.0, 320.0, 240.0), "fx"),
    (F.CameraIntrinsics, (800.0, 800.0, 320.0, False), "cy"),
    (kw(F.PBVS, plane=([0.0, 0.0, True], 1.0)), (), "plane normal"),
    (kw(F.PBVS, plane=([0.0, 0.0, 1.0], True)), (), "plane"),
    (kw(F.PBVS, plane=(np.array([False, False, True]), 1.0)), (), "plane normal"),
    (kw(F.PBVS, plane="ab"), (), "plane"),
    (kw(F.MomentsServo, desired_plane=(True, 0.0, 1.0)), (D, 1.0), "desired_plane"),
    (kw(F.pseudo_inverse, rcond="x"), (np.eye(3),), "rcond"),
    (kw(F.render_polygons, blur_sigma=None), ([D * 100 + 50], 200, 200), "blur_sigma"),
    (kw(F.contour_outline, levels=(True, 200.0)), (np.full((20, 20), 9, np.uint8),), "levels"),
    (kw(F.contour_outline, smooth_sigma="1"), (np.full((20, 20), 9, np.uint8),), "smooth_sigma"),
]

BAD_INPUTS += [
    *([] if NCIBVS is None else [(nc_velocity, (C, _DEPTH_28), InteractionError, "depth")]),
    (kw(PFS, weight_bounds=(0.0, 1.0, 2.0)), (D, 1.0, WAYPOINTS), PathError, "weight_bounds"),
]

KNOWN_BUGS: list = []


def _describe(f) -> str:
    return getattr(f, "__name__", None) or repr(f)


def _ids(rows):
    counts: dict = {}
    out = []
    for row in rows:
        name = _describe(row[0])
        counts[name] = counts.get(name, 0) + 1
        out.append(f"{name}-{counts[name]}")
    return out


def _check(f, args, exc, substring):
    try:
        result = f(*args)
    except BaseException as err:  # a PanicException is a BaseException
        if type(err).__name__ == "PanicException":
            pytest.fail(f"{_describe(f)} panicked: {err}")
        allowed = exc if isinstance(exc, tuple) else (exc,)
        assert type(err) in allowed, (
            f"expected {' or '.join(e.__name__ for e in allowed)}, "
            f"got {type(err).__module__}.{type(err).__name__}: {err}"
        )
        assert isinstance(err, ValueError)
        assert isinstance(err, fsvs.FsvsError)
        assert substring in str(err), f"message does not name {substring!r}: {err}"
        return
    if isinstance(result, np.ndarray) and result.dtype.kind in "fc":
        finite = bool(np.all(np.isfinite(result)))
    else:
        finite = True
    pytest.fail(f"{_describe(f)} did not raise (returned a value, all finite: {finite})")


@pytest.mark.parametrize(("f", "args", "exc", "substring"), BAD_INPUTS, ids=_ids(BAD_INPUTS))
def test_bad_input_raises_the_documented_error(f, args, exc, substring):
    _check(f, args, exc, substring)


@pytest.mark.parametrize(("f", "args", "name"), WRONG_TYPES, ids=_ids(WRONG_TYPES))
def test_a_wrong_type_is_a_type_error_naming_the_argument(f, args, name):
    with pytest.raises(TypeError) as info:
        f(*args)
    assert type(info.value) is TypeError, type(info.value)
    assert str(info.value).startswith(f"{name}: "), str(info.value)
    assert getattr(info.value, "parameter", None) == name


@pytest.mark.parametrize(
    ("f", "args", "exc", "substring"),
    [
        pytest.param(*row[:4], marks=pytest.mark.xfail(strict=True, reason=row[4]))
        for row in KNOWN_BUGS
    ],
    ids=_ids(KNOWN_BUGS),
)
def test_known_core_bugs(f, args, exc, substring):
    _check(f, args, exc, substring)


PUBLIC_CALLABLES = {
    "CameraIntrinsics",
    "cam_pixels_to_normalized",
    "cam_normalized_to_pixels",
    "fourier_descriptors",
    "inverse_fourier_descriptors",
    "resample_contour",
    "contour_area",
    "contour_centroid",
    "orient_contour",
    "fractional_shift",
    "estimate_shift",
    "shift_scores",
    "se3_exp",
    "se3_log",
    "so3_exp",
    "so3_log",
    "pose_to_matrix",
    "matrix_to_pose",
    "project_points",
    "warp_rotation",
    "estimate_homography",
    "interaction_matrix",
    "pseudo_inverse",
    "estimate_rotation",
    "taylor_warp",
    "IBVS",
    "ibvs_velocity",
    "FourierIBVS",
    "fourier_velocity",
    "fourier_set_weights",
    "CorrespondenceFreeIBVS",
    "cf_velocity",
    "StraightLineServo",
    "sl_velocity",
    "PathFollowingServo",
    "pf_velocity",
    "pf_weight_matrix",
    "polygon_moments",
    "moment_features",
    "MomentsServo",
    "mom_velocity",
    "PBVS",
    "pbvs_velocity",
    "pbvs_from_points",
    "AdaptiveGain",
    "register_contours",
    "reg_register",
    "ContourRegistration",
    "contour_pose",
    "decompose_homography",
    "target_plane",
    "contour_outline",
    "render_polygons",
    "distorted_pixels",
}


if NCIBVS is not None:
    PUBLIC_CALLABLES |= {"contour_normals", "NormalContourIBVS", "nc_velocity"}


def test_table_size_and_coverage():
    names = {_describe(row[0]).split("(")[0] for row in BAD_INPUTS}
    print(f"\n{len(BAD_INPUTS)} bad-input rows, {len(KNOWN_BUGS)} known-bug rows")
    assert len(BAD_INPUTS) >= 250
    missing = PUBLIC_CALLABLES - names
    assert not missing, f"no bad-input row for {sorted(missing)}"
    # every public function and class of the compiled module has a row
    public = {
        n
        for n in dir(fsvs._fsvs)
        if not n.startswith("_")
        and callable(getattr(fsvs._fsvs, n))
        and not (
            isinstance(getattr(fsvs._fsvs, n), type)
            and issubclass(getattr(fsvs._fsvs, n), Exception)
        )
        and n not in ("ShiftEstimate", "RotationEstimate", "Registration")  # results
    }
    assert public <= names, f"no row for {sorted(public - names)}"


# --------------------------------------------------------------------------
# extreme but valid inputs: a law either raises a ValueError subclass or
# returns a finite velocity (never NaN/inf)

LINE_5DOF = kw(sl_velocity, dof=DOF5)

EXTREME_VELOCITY_CALLS = [
    (ibvs_velocity, (D * 1e100,)),
    (ibvs_velocity, (D * 1e155,)),
    (kw(ibvs_velocity, interaction="mean"), (D * 1e155,)),
    (kw(ibvs_velocity, interaction="desired"), (D * 1e155,)),
    (ibvs_velocity, (C, 1e-320)),
    (ibvs_velocity, (C, 1e300)),
    (ibvs_velocity, (COLLINEAR,)),
    (ibvs_velocity, (FLAT,)),
    (fourier_velocity, (D * 1e155,)),
    (kw(fourier_velocity, interaction="desired"), (D * 1e155,)),
    (fourier_velocity, (C, 1e-320)),
    (fourier_velocity, (COLLINEAR,)),
    (cf_velocity, (D * 1e155,)),
    (cf_velocity, (D * 1e-160,)),
    (cf_velocity, (C, 1e-320)),
    (sl_velocity, (D * 1e155,)),
    (sl_velocity, (COLLINEAR,)),
    (sl_velocity, (FLAT,)),
    (LINE_5DOF, (COLLINEAR,)),
    (LINE_5DOF, (D * 1e155,)),
    (LINE_5DOF, (-D,)),
    (pf_velocity, (D * 1e155, T_OK)),
    (pf_velocity, (COLLINEAR, T_OK)),
    (pf_velocity, (C, np.vstack([np.c_[np.eye(3), [1e300, 0, 0]], [0, 0, 0, 1]]))),
    (lambda c: IBVS(D * 1e-150, 1.0).velocity(c), (C * 1e-150,)),
    (lambda c: IBVS(D, 1e-320).velocity(c), (C,)),
    (lambda c: IBVS(HUGE_PTS, 1.0).velocity(c), (C,)),
    (lambda c: IBVS(HUGE_PTS, 1.0, dof=["ry"]).velocity(c), (C,)),
    (lambda c: IBVS(HUGE_PTS, 1.0, interaction="current").velocity(c), (C,)),
    (lambda c: FIBVS(HUGE_PTS, 1.0).velocity(c), (C,)),
    (lambda c: FIBVS(D, 1.0, weights=np.full(N, 1e308)).velocity(c), (C,)),
    (lambda c: PFS(D, 1.0, WAYPOINTS, regularization=0.0).velocity(c, T_OK), (C,)),
    (lambda c: PFS(D, 1.0, WAYPOINTS, weight_bounds=(1.0, 1.0)).velocity(c, T_OK), (C,)),
]


@pytest.mark.parametrize(("f", "args"), EXTREME_VELOCITY_CALLS, ids=_ids(EXTREME_VELOCITY_CALLS))
def test_no_velocity_is_ever_non_finite(f, args):
    try:
        v = f(*args)
    except ValueError as err:
        assert isinstance(err, fsvs.FsvsError), f"{type(err).__name__}: {err}"
        return
    except BaseException as err:  # includes PanicException
        pytest.fail(f"{type(err).__module__}.{type(err).__name__}: {err}")
    assert v.shape == (6,)
    assert np.all(np.isfinite(v)), v


@pytest.mark.parametrize(
    "call",
    [
        lambda a: F.so3_exp([a, 0.0, 0.0]),
        lambda a: F.so3_exp([0.0, -a * 0.6, a * 0.8]),
        lambda a: F.se3_exp([1.0, 2.0, 3.0, 0.0, a, 0.0]),
        lambda a: F.pose_to_matrix([0.0, 0.0, 1.0, 0.0, 0.0, np.degrees(a)]),
    ],
    ids=["so3_exp", "so3_exp-oblique", "se3_exp", "pose_to_matrix"],
)
def test_rotation_angles_up_to_1e6_rad_are_rotations_and_larger_ones_are_rejected(call):
    """|theta| <= 1e6 rad gives a finite rotation; above, a GeometryError that shows the angle
    (huge finite angles used to give NaN matrices, then an "angle inf rad" message)."""
    for angle in (0.0, 1e-300, 1.0, 1e3, 0.999999e6):
        m = np.asarray(call(angle))
        assert np.all(np.isfinite(m)), (angle, m)
        r = m[:3, :3]
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-9)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-9)
    for angle in (1.0000001e6, 1e200, 1e300):
        with pytest.raises(GeometryError, match="too large") as info:
            call(angle)
        assert "inf rad" not in str(info.value), str(info.value)


# --------------------------------------------------------------------------
# no input may crash the interpreter: run every row in a fresh process

_CHILD = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import test_errors as t
rows = [r[:4] for r in t.BAD_INPUTS + t.KNOWN_BUGS]
rows += [(f, a, None, None) for f, a in t.EXTREME_VELOCITY_CALLS]
kinds = {}
for f, args, _exc, _sub in rows:
    try:
        f(*args)
        kind = "returned"
    except BaseException as err:
        kind = type(err).__module__ + "." + type(err).__name__
    kinds[kind] = kinds.get(kind, 0) + 1
print(json.dumps({"rows": len(rows), "kinds": kinds}))
"""


def test_no_row_crashes_or_panics_in_a_fresh_interpreter():
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, str(Path(__file__).parent)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    print("\nfresh-interpreter run:", report)
    assert report["rows"] == len(BAD_INPUTS) + len(KNOWN_BUGS) + len(EXTREME_VELOCITY_CALLS)
    assert not [k for k in report["kinds"] if "Panic" in k], report
