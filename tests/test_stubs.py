"""The type stubs of the compiled core match the runtime module (mypy stubtest)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import fsvs
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _stubtest() -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "fsvs._fsvs", "--concise"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_stubtest_passes():
    """mypy's stubtest finds no mismatch between _fsvs.pyi and the compiled module."""
    proc = _stubtest()
    print(proc.stdout[-5000:])
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-2000:]


def test_every_name_in_all_exists():
    missing = [name for name in fsvs.__all__ if not hasattr(fsvs, name)]
    assert not missing
    assert len(set(fsvs.__all__)) == len(fsvs.__all__)
    # everything public in the compiled module is re-exported
    core = {n for n in dir(fsvs._fsvs) if not n.startswith("_")}
    assert core <= set(fsvs.__all__), sorted(core - set(fsvs.__all__))
    assert "__version__" in fsvs.__all__ and isinstance(fsvs.__version__, str)


def test_stub_names_exist_at_runtime():
    """Every top-level name the stub declares exists in fsvs._fsvs (a cheap stubtest subset)."""
    import ast

    tree = ast.parse((ROOT / "python" / "fsvs" / "_fsvs.pyi").read_text())
    declared = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            declared.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            declared.add(node.target.id)
    declared = {n for n in declared if not n.startswith("_") or n == "__version__"}
    missing = sorted(n for n in declared if not hasattr(fsvs._fsvs, n))
    assert not missing


def test_exceptions_are_value_errors():
    for name in (
        "FsvsError",
        "ContourError",
        "CameraError",
        "ShiftError",
        "InteractionError",
        "LawError",
        "RotationError",
        "GeometryError",
        "PathError",
    ):
        cls = getattr(fsvs, name)
        assert issubclass(cls, ValueError), name
        assert issubclass(cls, fsvs.FsvsError), name


_CAM = fsvs.CameraIntrinsics(800.0, 800.0, 320.0, 240.0)
_T = np.linspace(0, 2 * np.pi, 16, endpoint=False)
_PTS = np.column_stack([0.1 * np.cos(_T), 0.07 * np.sin(_T) + 0.01 * np.cos(3 * _T)])
_POSE = np.eye(4)
_POSE[2, 3] = 1.0

# (callable, keyword arguments as documented in _fsvs.pyi and docs/conventions.md)
KEYWORD_CALLS = [
    (fsvs.estimate_shift, {"current": _PTS, "desired": _PTS, "method": "phase"}),
    (fsvs.shift_scores, {"current": _PTS, "desired": _PTS, "method": "affine"}),
    (fsvs.estimate_rotation, {"current": _PTS, "desired": _PTS, "axes": "x"}),
    (fsvs.taylor_warp, {"points": _PTS, "theta_u": [0.0, 0.0, 0.1], "order": 2}),
    (fsvs.pseudo_inverse, {"matrix": np.eye(3), "rcond": 1e-6}),
    (fsvs.se3_exp, {"twist": np.zeros(6)}),
    (fsvs.so3_log, {"rotation": np.eye(3)}),
    (fsvs.pose_to_matrix, {"pose": np.zeros(6)}),
    (fsvs.matrix_to_pose, {"matrix": np.eye(4)}),
    (fsvs.estimate_homography, {"current": _PTS, "desired": _PTS}),
    (fsvs.IBVS, {"desired": _PTS, "depth": 1.0, "gain": 0.5, "interaction": "mean"}),
    (_CAM.pixels_to_normalized, {"pixels": _PTS}),
    # these were named points_ / descriptors_ at runtime (the PyO3 argument names)
    (fsvs.fourier_descriptors, {"points": _PTS}),
    (fsvs.inverse_fourier_descriptors, {"descriptors": np.fft.fft(_PTS @ [1, 1j])}),
    (fsvs.resample_contour, {"points": _PTS, "n": 16}),
    (fsvs.contour_area, {"points": _PTS}),
    (fsvs.contour_centroid, {"points": _PTS}),
    (fsvs.orient_contour, {"points": _PTS}),
    (fsvs.fractional_shift, {"points": _PTS, "delta": 0.5}),
    (fsvs.interaction_matrix, {"points": _PTS, "depth": 1.0}),
    (fsvs.project_points, {"cMo": _POSE, "points": np.zeros((3, 3))}),
    (fsvs.warp_rotation, {"points": _PTS, "rotation": np.eye(3)}),
    (_CAM.normalized_to_pixels, {"points": _PTS}),
    (fsvs.so3_exp, {"theta_u": [0.0, 0.1, 0.0]}),
    (fsvs.se3_log, {"matrix": _POSE}),
    (
        fsvs.estimate_shift,
        {"current": _PTS, "desired": _PTS, "refine": False, "tie_tolerance": 0.001},
    ),
    (fsvs.FourierIBVS, {"desired": _PTS, "depth": 1.0, "frequencies": 8, "weights": None}),
    (fsvs.CorrespondenceFreeIBVS, {"desired": _PTS, "depth": 1.0, "shift_method": "phase"}),
    (
        fsvs.StraightLineServo,
        {"desired": _PTS, "depth": 1.0, "estimator": "fourier", "dof": ["tx", "rx"]},
    ),
    (fsvs.PathFollowingServo, {"desired": _PTS, "depth": 1.0, "waypoints": np.zeros((0, 4, 4))}),
]


def _kw_id(row):
    return getattr(row[0], "__name__", repr(row[0]))


@pytest.mark.parametrize(("f", "kwargs"), KEYWORD_CALLS, ids=[_kw_id(r) for r in KEYWORD_CALLS])
def test_documented_keyword_arguments(f, kwargs):
    f(**kwargs)
