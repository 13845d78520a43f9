"""The package layout (issue #16): the old import paths still work, every module imports
on its own, no module imports another's private names, and there is no import cycle."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "python" / "fsvs"

#: The public names of the modules before the restructuring, importable from the same
#: path: deprecated aliases (warn) ...
DEPRECATED = {
    "fsvs.scenario": (
        "fsvs.config",
        "ADAPTIVE_GAIN_METHODS CORRESPONDENCES CORRESPONDENCE_METHODS Camera CameraError "
        "CameraIntrinsics DEPTH_MODES DOF_NAMES FEATURES IMAGE_ERRORS IMAGE_METHODS "
        "INTERACTIONS ImageSpec METHODS METHOD_ONLY POSE_SOURCES PathSpec Pose "
        "REGISTERING_METHODS SHAPES SHIFT_METHODS Scenario ScenarioError Target "
        "builtin_scenario_path builtin_scenarios load_scenario read_scenario_dict "
        "scenario_from_dict with_method",
    ),
    "fsvs.simulator": (
        "fsvs.sim",
        "AdaptiveGain CORRESPONDENCE_METHODS ContourRegistration CorrespondenceFreeIBVS "
        "DIVERGENCE_FACTOR DIVERGENCE_GROWTH_STEPS DOF_NAMES FourierIBVS IBVS "
        "MAX_SYMMETRY_ORDER Measurement MomentsServo PBVS PathFollowingServo "
        "REGISTERING_METHODS STATUSES Scenario ScenarioError SimulationResult Simulator "
        "StepRecord StraightLineServo TargetError integrate inverse_depth_plane invert_pose "
        "make_target object_points plane_in_camera pose_to_matrix project_points rms_error "
        "saturate se3_exp segment_distance simulate so3_log symmetry_twins",
    ),
    "fsvs.plots": (
        "fsvs.viz",
        "SimulationResult compare_paths invert_pose plot_camera_path plot_error "
        "plot_image_plane plot_path_following plot_shift plot_velocity "
        "plot_velocity_agreement plot_velocity_residual plot_weight_heatmap "
        "plot_weight_spread plot_weights polyline_deviation save_figures segment_distance",
    ),
    "fsvs.targets": (
        "fsvs.config.targets",
        "TargetError blob blob_coefficients circle contour_area ellipse flower make_target "
        "object_points orient_contour polygon rectangle resample_contour star",
    ),
    "fsvs.paper_figures": (
        "fsvs.viz.paper_figures",
        "Camera FIG1_AXES FIG1_MODEL FIG1_ROTATION_DEG FIG1_TAYLOR_DEG FIG2_SCENARIO "
        "FIG3_SCENARIO Fig1Views Scenario SimulationResult Simulator StraightLineServo "
        "builtin_scenario_path estimate_rotation fig1_figures fig1_views fig2_fig3_errors "
        "fig2_fig3_figures invert_pose main orbit_start pose_errors read_scenario_dict "
        "run_start scenario_from_dict so3_exp so3_log taylor_warp warp_rotation",
    ),
    "fsvs.image_cli": ("fsvs.cli.image", "TRACK_COLUMNS TRACK_STAGES add_commands"),
}
#: ... and packages of the same name (no warning).
KEPT = {
    "fsvs.imaging": "AmbiguousContourError BorderContactError CORRESPONDENCE_LAWS CameraFile "
    "CameraFileError CameraIntrinsics ContourLaw ContourPixels CorrespondenceFreeIBVS "
    "DEFAULT_BACKGROUND DEFAULT_FOREGROUND IMAGE_REGISTRATION_FACTOR ImageError "
    "ImageReadError ImageSensor MAX_RENDER_PIXELS MomentsServo NoContourError "
    "NormalContourIBVS PBVS RenderError StraightLineServo VELOCITY_METHODS anchor_contour "
    "check_velocity_method contour_normals contour_outline contour_pixels distorted_pixels "
    "edge_slope extract_contour grey_noise_for_pixel_sigma load_camera orient_contour "
    "pixels_to_normalized plane_depths project_pixels project_points read_image "
    "render_polygons render_target require_cv2 resample_contour velocity_from_contours",
    "fsvs.campaign": "Campaign CampaignResult MAX_BINS METHOD_VARIANTS MIN_BINS Pose Range "
    "SHAPES SUMMARY_COLUMNS ScenarioError Start TRIALS_PER_BIN TRIAL_COLUMNS "
    "builtin_campaign_path builtin_campaigns builtin_scenario_path builtin_scenarios "
    "campaign_from_dict load_campaign matrix_to_pose plot_success_rate pose_to_matrix "
    "read_scenario_dict read_trials run_campaign sample_start sample_starts "
    "scenario_from_dict so3_exp split_method start_matrix trial_scenario_dict wilson_interval",
    "fsvs.cli": "CORRESPONDENCE_FREE_RUNS DEMO_SCENARIO main summary_lines",
}


def _modules() -> list[str]:
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


@pytest.mark.parametrize("old", sorted(DEPRECATED))
def test_old_module_paths_import_and_warn(old: str) -> None:
    home, names = DEPRECATED[old]
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=home.replace(".", r"\.")):
        module = importlib.import_module(old)
    new = importlib.import_module(home)
    for name in names.split():
        assert hasattr(module, name), f"{old}.{name}"
        if hasattr(new, name):
            assert getattr(module, name) is getattr(new, name), name


@pytest.mark.parametrize("path", sorted(KEPT))
def test_kept_module_paths_keep_their_names(path: str) -> None:
    module = importlib.import_module(path)
    missing = [n for n in KEPT[path].split() if not hasattr(module, n)]
    assert not missing


def test_every_module_imports_alone_without_deprecated_paths() -> None:
    """Each module in a fresh interpreter; only the aliases themselves may warn."""
    script = (
        "import importlib, sys, warnings\n"
        "name = sys.argv[1]\n"
        "if name not in sys.argv[2:]:\n"
        "    warnings.simplefilter('error', DeprecationWarning)\n"
        "importlib.import_module(name)\n"
    )
    for name in _modules():
        if name == "fsvs.__main__":
            continue
        done = subprocess.run(
            [sys.executable, "-c", script, name, *DEPRECATED],
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, f"{name}: {done.stderr}"


def _module_level_imports(path: Path, name: str) -> list[tuple[str, list[str]]]:
    """(module, imported names) of the relative imports run when ``name`` is imported (not
    those in functions or under ``if TYPE_CHECKING``)."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package.split(".")
            base = base[: len(base) - node.level + 1]
            module = ".".join(base + ([node.module] if node.module else []))
            out.append((module, [a.name for a in node.names]))
    return out


def test_no_module_imports_private_names_of_another() -> None:
    found = []
    for name in _modules():
        path = PACKAGE.parent / (name.replace(".", "/") + ".py")
        if not path.exists():
            path = PACKAGE.parent / name.replace(".", "/") / "__init__.py"
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level and node.module != "_fsvs":
                found += [f"{name}: {a.name}" for a in node.names if a.name.startswith("_")]
    assert not found


def test_no_import_cycle() -> None:
    """Module-level imports form no cycle; importing ``fsvs.a.b`` from outside ``fsvs.a``
    also runs ``fsvs/a/__init__.py``."""
    modules = set(_modules())
    edges: dict[str, set[str]] = {m: set() for m in modules}
    for name in modules:
        path = PACKAGE.parent / (name.replace(".", "/") + ".py")
        if not path.exists():
            path = PACKAGE.parent / name.replace(".", "/") / "__init__.py"
        for module, imported in _module_level_imports(path, name):
            targets = [f"{module}.{n}" for n in imported if f"{module}.{n}" in modules]
            targets += [module] if module in modules and len(targets) < len(imported) else []
            for target in targets:
                parts = target.split(".")
                for i in range(2, len(parts)):  # the packages run on the way down
                    parent = ".".join(parts[:i])
                    if not (name == parent or name.startswith(parent + ".")):
                        edges[name].add(parent)
                edges[name].add(target)
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(edges[node]):
            if state.get(nxt) == 1:
                raise AssertionError(" -> ".join([*trail, node, nxt]))
            if nxt not in state:
                visit(nxt, [*trail, node])
        state[node] = 2

    for module in sorted(modules):
        if module not in state:
            visit(module, [])


def test_modules_stay_small() -> None:
    """One concern per module: none much over 600 lines (the stubs are the core's)."""
    sizes = {
        str(p.relative_to(PACKAGE)): len(p.read_text().splitlines()) for p in PACKAGE.rglob("*.py")
    }
    assert {k: v for k, v in sizes.items() if v > 620} == {}
