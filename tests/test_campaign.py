"""Convergence campaigns (fsvs.campaign, ``fsvs campaign``): validation, start geometry,
determinism across backends, the summary statistics and the command line."""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path
from typing import Any, Optional

import numpy as np
import pytest
from conftest import axis_angle_matrix, rigid_inverse, so3_exp_series
from fsvs import cli
from fsvs import config as scenario_module
from fsvs.campaign import (
    SUMMARY_COLUMNS,
    TRIAL_COLUMNS,
    CampaignResult,
    builtin_campaign_path,
    builtin_campaigns,
    campaign_from_dict,
    load_campaign,
    run_campaign,
    sample_starts,
    trial_scenario_dict,
)
from fsvs.config import ScenarioError, read_scenario_dict, scenario_from_dict
from fsvs.sim import simulate

#: A small campaign: 32 points, a high gain and a loose tolerance keep every run short
#: (<= 150 iterations); the wide in-plane range gives failures as well as successes.
SMALL = """
name = "small"
base = "paper-fig5-correspondence-free"
methods = ["ibvs", "correspondence-free"]
trials = 6
seed = 7

[start]
tilt_deg = [0.0, 35.0]
inplane_deg = [-150.0, 150.0]
distance_m = [0.85, 1.2]

[target]
n_points = 32
sample_offset = 5

[noise]
pixel_sigma = [0.0, 0.3]

[override]
max_iterations = 150
tolerance = 1e-3
gain = 1.5
"""

OUTPUTS = ["success-vs-inplane.png", "success-vs-tilt.png", "summary.csv", "summary.md"]


def write(tmp_path: Path, text: str, name: str = "campaign.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def pose_matrix(pose: Any) -> np.ndarray:
    """Pose vector (metres, theta-u degrees) -> 4x4, independent of fsvs (series exp)."""
    pose = np.asarray(pose, dtype=float)
    out = np.eye(4)
    out[:3, :3] = so3_exp_series(np.radians(pose[3:]))
    out[:3, 3] = pose[:3]
    return out


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def replace_line(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


INVALID = [
    ("unknown top key", replace_line(SMALL, "seed = 7", "seed = 7\ntrails = 3"), "trails"),
    ("unknown method", replace_line(SMALL, '"ibvs", ', '"ibvss", '), "methods"),
    (
        "path following",
        replace_line(SMALL, '"ibvs", ', '"path-following", '),
        "methods",
    ),
    ("duplicate methods", replace_line(SMALL, '"correspondence-free"]', '"ibvs"]'), "methods"),
    ("float trials", replace_line(SMALL, "trials = 6", "trials = 6.0"), "trials"),
    ("no trials", replace_line(SMALL, "trials = 6", ""), "trials"),
    ("negative seed", replace_line(SMALL, "seed = 7", "seed = -1"), "seed"),
    ("unknown base", replace_line(SMALL, '"paper-fig5-correspondence-free"', '"fig5"'), "base"),
    (
        "tilt out of range",
        replace_line(SMALL, "[0.0, 35.0]", "[0.0, 95.0]"),
        "start.tilt_deg",
    ),
    ("tilt reversed", replace_line(SMALL, "[0.0, 35.0]", "[35.0, 0.0]"), "start.tilt_deg"),
    ("tilt not a range", replace_line(SMALL, "[0.0, 35.0]", '"steep"'), "start.tilt_deg"),
    (
        "unknown start key",
        replace_line(SMALL, "distance_m = [0.85, 1.2]", "distance_m = [0.85, 1.2]\ntilt = 3"),
        "start.tilt",
    ),
    ("no distance", replace_line(SMALL, "distance_m = [0.85, 1.2]", ""), "start.distance_m"),
    ("zero distance", replace_line(SMALL, "[0.85, 1.2]", "[0.0, 1.2]"), "start.distance_m"),
    ("negative sigma", replace_line(SMALL, "[0.0, 0.3]", "[-0.1, 0.3]"), "noise.pixel_sigma"),
    ("unknown shape", replace_line(SMALL, "n_points = 32", 'shapes = ["blobb"]'), "target.shapes"),
    (
        "target key no shape takes",
        replace_line(SMALL, "n_points = 32", "n_points = 32\npetals = 4"),
        "target.petals",
    ),
    ("bad target value", replace_line(SMALL, "n_points = 32", "n_points = 4"), "target.n_points"),
    (
        "shape without its keys",
        replace_line(SMALL, "n_points = 32", 'shapes = ["blob", "points"]'),
        "target.shapes",
    ),
    ("override seed", replace_line(SMALL, "gain = 1.5", "seed = 3"), "override.seed"),
    ("override method", replace_line(SMALL, "gain = 1.5", 'method = "ibvs"'), "override.method"),
    (
        "override bad value",
        replace_line(SMALL, "max_iterations = 150", "max_iterations = 0"),
        "override.max_iterations",
    ),
    ("override unknown", replace_line(SMALL, "gain = 1.5", "gian = 1.5"), "override.gian"),
    (
        "override for an absent method",
        replace_line(SMALL, "gain = 1.5", "rotation_gain = 1.0"),
        "override.rotation_gain",
    ),
    (
        "override bad table value",
        replace_line(SMALL, "gain = 1.5", "gain = 1.5\n[override.camera]\nfx = -1.0"),
        "override.camera.fx",
    ),
    ("unknown variant", replace_line(SMALL, '"ibvs", ', '"straight-line:truth", '), "methods"),
    (
        "override correspondence without its methods",
        replace_line(SMALL, "gain = 1.5", 'correspondence = "true"'),
        "override.correspondence",
    ),
    (
        "image features with ibvs",
        replace_line(SMALL, "gain = 1.5", 'features = "image"'),
        "methods",
    ),
]


@pytest.mark.parametrize(("label", "text", "key"), INVALID, ids=[c[0] for c in INVALID])
def test_invalid_campaign_exits_2_naming_file_and_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], label: str, text: str, key: str
) -> None:
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert cli.main(["campaign", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"fsvs: error: {path}: {key}: "), err
    assert "Traceback" not in err
    assert not out.exists()  # nothing ran


def test_invalid_base_scenario_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "base.toml").write_text(
        'name = "b"\nmethod = "ibvs"\ngain = -1.0\n[camera]\nfx = 800.0\nfy = 800.0\n'
        'cx = 320.0\ncy = 240.0\nwidth = 640\nheight = 480\n[target]\nshape = "circle"\n'
        "[desired]\ncMo = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]\n[start]\ncdMc = [0.0, 0.0, 0.0, 0.0, "
        "0.0, 0.0]\n"
    )
    path = write(tmp_path, replace_line(SMALL, '"paper-fig5-correspondence-free"', '"base.toml"'))
    assert cli.main(["campaign", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"fsvs: error: {tmp_path / 'base.toml'}: gain: "), err


@pytest.mark.parametrize(
    "args",
    [["--trials", "0"], ["--workers", "zero"], ["--workers", "2", "--dask", "tcp://x:1"]],
)
def test_invalid_options_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str]
) -> None:
    path = write(tmp_path, SMALL)
    assert cli.main(["campaign", str(path), "--out", str(tmp_path / "out"), *args]) == 2
    assert not (tmp_path / "out").exists()
    assert "Traceback" not in capsys.readouterr().err


def test_missing_file_and_missing_dask(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    missing = tmp_path / "nope.toml"
    assert cli.main(["campaign", str(missing)]) == 2
    assert capsys.readouterr().err.startswith(f"fsvs: error: {missing}: no such file")
    path = write(tmp_path, SMALL)
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    assert cli.main(["campaign", str(path), "--dask", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert "--dask" in err and "install dask[distributed]" in err


# --------------------------------------------------------------------------------------------
# Start geometry
# --------------------------------------------------------------------------------------------


def test_start_geometry_matches_the_requested_draws(tmp_path: Path) -> None:
    # A base whose desired pose is neither fronto-parallel nor centred: the start is
    # defined relative to the target, so it must not depend on the desired pose.
    base = read_scenario_dict(
        scenario_module.builtin_scenario_path("paper-fig5-correspondence-free")
    )
    desired = [0.02, -0.01, 0.9, 5.0, -3.0, 10.0]
    base["desired"] = {"cMo": desired}
    data: dict[str, Any] = {
        "base": "base.toml",
        "methods": ["ibvs"],
        "trials": 300,
        "seed": 11,
        "start": {
            "tilt_deg": [0.0, 80.0],
            "inplane_deg": [-180.0, 180.0],
            "distance_m": [0.5, 2.0],
            "offset_m": [0.0, 0.05],
        },
    }
    (tmp_path / "base.toml").write_text(_toml(base))
    campaign = campaign_from_dict(data, source=str(tmp_path / "campaign.toml"))
    starts = sample_starts(campaign)
    assert len(starts) == 300
    cdMo = pose_matrix(desired)
    z = np.array([0.0, 0.0, 1.0])
    for s in starts:
        assert 0.0 <= s.tilt_deg <= 80.0 and -180.0 <= s.inplane_deg <= 180.0
        assert 0.5 <= s.distance_m <= 2.0 and 0.0 <= s.offset_m <= 0.05
        oMc = rigid_inverse(cdMo) @ pose_matrix(s.cdMc)  # start camera in the target frame
        rotation, centre = oMc[:3, :3], oMc[:3, 3]
        axis = rotation[:, 2]  # optical axis in the target frame
        # tilt: the angle between the optical axis and the target normal (+z, away
        # from the camera: at tilt 0 the camera looks straight at the target)
        tilt = math.degrees(math.acos(np.clip(axis @ z, -1.0, 1.0)))
        assert tilt == pytest.approx(s.tilt_deg, abs=1e-6)
        assert centre[2] < 0.0  # in front of the target, on its visible side
        # the optical axis passes through the look-at point, at the drawn distance
        b = math.radians(s.offset_direction_deg)
        look_at = s.offset_m * np.array([math.cos(b), math.sin(b), 0.0])
        to_look_at = look_at - centre
        assert np.linalg.norm(to_look_at) == pytest.approx(s.distance_m, abs=1e-9)
        assert np.linalg.norm(np.cross(to_look_at, axis)) < 1e-9 and to_look_at @ axis > 0.0
        if s.offset_m == 0.0:
            assert np.linalg.norm(centre) == pytest.approx(s.distance_m, abs=1e-9)
        # azimuth: the direction of the camera centre around the normal
        if s.tilt_deg > 1e-3:
            azimuth = math.degrees(math.atan2(-to_look_at[1], -to_look_at[0])) % 360.0
            assert (azimuth - s.azimuth_deg + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-6)
        # in-plane angle: the rotation about the optical axis that is left after the
        # smallest rotation taking the target z axis onto the optical axis
        cross = np.cross(z, axis)
        if np.linalg.norm(cross) > 1e-12:
            smallest = axis_angle_matrix(cross, math.radians(tilt))
        else:
            smallest = np.eye(3)
        spin = smallest.T @ rotation
        assert spin[:, 2] == pytest.approx(z, abs=1e-9)
        inplane = math.degrees(math.atan2(spin[1, 0], spin[0, 0]))
        assert (inplane - s.inplane_deg + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-6)


def test_zero_draws_give_the_desired_pose() -> None:
    data = {
        "base": "paper-fig5-correspondence-free",
        "methods": ["ibvs"],
        "trials": 3,
        "start": {"tilt_deg": 0.0, "inplane_deg": 0.0, "distance_m": 1.0},
    }
    for start in sample_starts(campaign_from_dict(data)):
        assert np.allclose(start.cdMc, 0.0, atol=1e-12)


def test_starts_are_deterministic_per_trial(tmp_path: Path) -> None:
    campaign = load_campaign(write(tmp_path, SMALL))
    first = sample_starts(campaign)
    assert sample_starts(campaign) == first
    assert sample_starts(campaign.with_trials(20))[: len(first)] == first
    assert sample_starts(campaign.with_trials(2)) == first[:2]
    assert len({s.seed for s in first}) == len(first)  # a noise seed per trial
    other = campaign_from_dict(
        read_scenario_dict(write(tmp_path, SMALL.replace("seed = 7", "seed = 8"), "other.toml")),
        str(tmp_path / "other.toml"),
    )
    assert sample_starts(other)[0].cdMc != first[0].cdMc


def _toml(data: dict[str, Any], prefix: str = "") -> str:
    """A tiny TOML writer for scenario dicts (scalars, arrays, one level of tables)."""
    lines = []
    tables = []
    for key, value in data.items():
        if isinstance(value, dict):
            tables.append((key, value))
        else:
            lines.append(f"{key} = {_value(value)}")
    for key, value in tables:
        lines.append(f"[{prefix}{key}]")
        lines.extend(f"{k} = {_value(v)}" for k, v in value.items())
    return "\n".join(lines) + "\n"


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    return repr(value)


# --------------------------------------------------------------------------------------------
# Running: same starts, same rows whatever the backend
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_campaign(tmp_path_factory: pytest.TempPathFactory) -> Any:
    folder = tmp_path_factory.mktemp("campaign")
    return load_campaign(write(folder, SMALL))


@pytest.fixture(scope="module")
def serial(small_campaign: Any) -> CampaignResult:
    return run_campaign(small_campaign, workers=1)


def test_every_method_runs_from_the_same_starts(
    small_campaign: Any, serial: CampaignResult
) -> None:
    rows = serial.trials
    methods = list(small_campaign.methods)
    assert len(rows) == small_campaign.trials * len(methods)
    assert [r["method"] for r in rows] == methods * small_campaign.trials
    start_columns = TRIAL_COLUMNS[: TRIAL_COLUMNS.index("status")]
    for trial in range(small_campaign.trials):
        group = [r for r in rows if r["trial"] == trial]
        assert [r["method"] for r in group] == methods
        for column in start_columns:
            if column != "method":
                assert len({repr(r[column]) for r in group}) == 1, column
    # The run scenarios differ only in the method (and the run name) ...
    start = serial.starts[0]
    a, b = (trial_scenario_dict(small_campaign, start, m) for m in methods)
    assert {k for k in a if a[k] != b[k]} == {"method", "name"}
    # ... and the simulated runs start from the same camera pose, with the same noise.
    first = [
        simulate(scenario_from_dict(trial_scenario_dict(small_campaign, start, m))) for m in methods
    ]
    np.testing.assert_array_equal(first[0].poses[0], first[1].poses[0])
    np.testing.assert_array_equal(first[0].points[0], first[1].points[0])


def test_outcomes_are_mixed(serial: CampaignResult) -> None:
    statuses = {r["status"] for r in serial.trials}
    assert "converged" in statuses and len(statuses) > 1, statuses  # the summary has work
    assert all(r["iterations"] <= 150 for r in serial.trials)


def _tables(result: CampaignResult, folder: Path) -> tuple[bytes, bytes]:
    result.write(folder, plots=False)
    return (folder / "trials.csv").read_bytes(), (folder / "summary.csv").read_bytes()


def test_process_pool_and_dask_give_the_same_tables(
    small_campaign: Any, serial: CampaignResult, tmp_path: Path
) -> None:
    distributed = pytest.importorskip("distributed")
    expected = _tables(serial, tmp_path / "serial")
    pool = run_campaign(small_campaign, workers=2)
    assert pool.backend == "processes" and pool.workers == 2
    assert _tables(pool, tmp_path / "pool") == expected
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = run_campaign(small_campaign, client=client)
        assert dask.backend == "dask"
        assert _tables(dask, tmp_path / "dask") == expected
        # The command line on the same scheduler writes the same tables too.
        out = tmp_path / "cli"
        code = cli.main(
            [
                "campaign",
                small_campaign.source,
                "--dask",
                cluster.scheduler_address,
                "--out",
                str(out),
                "--no-plots",
                "--quiet",
            ]
        )
        assert code == 0
        assert (out / "trials.csv").read_bytes() == expected[0]
        assert (out / "summary.csv").read_bytes() == expected[1]


def _number(text: str) -> float:
    return float(text) if text != "" else math.nan


def test_summary_matches_an_independent_computation(serial: CampaignResult, tmp_path: Path) -> None:
    serial.write(tmp_path, plots=False)
    trials = read_csv(tmp_path / "trials.csv")
    summary = read_csv(tmp_path / "summary.csv")
    assert list(trials[0]) == list(TRIAL_COLUMNS)
    assert list(summary[0]) == list(SUMMARY_COLUMNS)
    assert [row["method"] for row in summary] == list(serial.campaign.methods)
    for row in summary:
        runs = [t for t in trials if t["method"] == row["method"]]
        ok = [t for t in runs if t["status"] == "converged"]
        assert int(row["runs"]) == len(runs) == serial.campaign.trials
        assert int(row["converged"]) == len(ok)
        assert float(row["success_rate"]) == pytest.approx(len(ok) / len(runs), abs=0.0)
        for status in ("target_lost", "diverged", "max_iterations", "error"):
            share = sum(t["status"] == status for t in runs) / len(runs)
            assert float(row[f"{status}_rate"]) == share
        iterations = np.array([float(t["iterations"]) for t in ok])
        error = np.array([float(t["final_translation_error_m"]) for t in ok])
        deviation = np.array([float(t["max_line_deviation_m"]) for t in ok])
        length = np.array([float(t["path_length_m"]) for t in ok])
        expected = {
            "median_iterations": np.median(iterations),
            "p95_iterations": np.percentile(iterations, 95),
            "median_final_translation_error_m": np.median(error),
            "p95_final_translation_error_m": np.percentile(error, 95),
            "median_max_line_deviation_m": np.median(deviation),
            "median_path_length_m": np.median(length),
        }
        for key, value in expected.items():
            assert _number(row[key]) == pytest.approx(float(value), rel=1e-12), key


def test_a_failing_run_is_recorded_not_fatal(
    small_campaign: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    import fsvs.sim.simulator

    real = fsvs.sim.simulator.simulate

    def flaky(scenario: Any, progress: bool = False) -> Any:
        if scenario.method == "correspondence-free" and scenario.name.endswith(
            ("00001-correspondence-free", "00003-correspondence-free")
        ):
            raise ScenarioError(scenario.source, "target.shape", "this method cannot do blobs")
        if scenario.method == "ibvs" and "00002" in scenario.name:
            raise RuntimeError("a bug")
        return real(scenario, progress)

    monkeypatch.setattr(fsvs.sim.simulator, "simulate", flaky)
    result = run_campaign(small_campaign.with_trials(4), workers=1)
    errors = [
        (r["trial"], r["method"], r["message"]) for r in result.trials if r["status"] == "error"
    ]
    assert [(t, m) for t, m, _ in errors] == [
        (1, "correspondence-free"),
        (2, "ibvs"),
        (3, "correspondence-free"),
    ]
    assert errors[0][2].endswith(
        "(trial 1, correspondence-free): target.shape: this method cannot do blobs"
    )
    assert errors[1][2] == "RuntimeError: a bug"
    rates = {row["method"]: row["error_rate"] for row in result.summary()}
    assert rates == {"ibvs": 0.25, "correspondence-free": 0.5}
    assert "## Errors" in result.markdown()


#: A campaign with a blob seed drawn per trial (the base's blob, 32 points; short runs).
RANDOM_BLOBS: dict[str, Any] = {
    "name": "random-blobs",
    "base": "paper-fig5-correspondence-free",
    "methods": ["ibvs", "correspondence-free"],
    "trials": 3,
    "seed": 5,
    "start": {"tilt_deg": [0.0, 20.0], "inplane_deg": [-60.0, 60.0], "distance_m": [0.9, 1.1]},
    "target": {"shapes": ["blob"], "random_blob_seed": True, "n_points": 32, "sample_offset": 5},
    "override": {"max_iterations": 60, "tolerance": 1e-3, "gain": 1.5},
}


def _independent_blob_seeds(campaign: Any, trial: int, valid: Any) -> int:
    """The documented draw order (docs/campaign.md, Determinism), redone with numpy."""
    rng = np.random.default_rng([campaign.seed, trial])
    for bounds in (campaign.tilt_deg, (0.0, 360.0), campaign.inplane_deg, campaign.distance_m):
        rng.uniform(*bounds)
    rng.uniform(*campaign.offset_m)
    rng.uniform(0.0, 360.0)  # offset direction
    rng.integers(0, len(campaign.shapes))
    rng.uniform(*campaign.pixel_sigma)
    rng.integers(0, 2**31)  # noise seed
    while True:
        seed = int(rng.integers(0, 2**31))
        if valid(seed):
            return seed


def test_random_blob_seed_gives_a_valid_recorded_blob_per_trial(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import fsvs.config.targets
    from fsvs.config.targets import TargetError, blob, blob_coefficients

    campaign = campaign_from_dict(RANDOM_BLOBS)
    assert campaign.random_blob_seed and "seed" not in RANDOM_BLOBS["target"]
    # Distinct per trial, and the same for the same campaign seed (whatever the number
    # of trials); another campaign seed draws other blobs.
    many = sample_starts(campaign.with_trials(200))
    seeds = [s.target_seed for s in many]
    assert all(isinstance(s, int) and 0 <= s < 2**31 for s in seeds)
    assert len(set(seeds)) == len(seeds)
    assert [s.target_seed for s in sample_starts(campaign_from_dict(RANDOM_BLOBS))] == seeds[:3]
    other = sample_starts(campaign_from_dict({**RANDOM_BLOBS, "seed": 6}).with_trials(200))
    assert not {s.target_seed for s in other} & set(seeds)
    # Every seed gives a valid blob: the run's target has that seed and builds; its
    # radius (from the harmonic coefficients, densely sampled) is positive everywhere
    # and at least the 5 % of the size that fsvs.config.targets.blob asks for at the samples.
    size = campaign.base_data["target"]["size"]
    theta = np.linspace(0.0, 2.0 * np.pi, 4096, endpoint=False)
    h = np.arange(2, 7)

    def builds(seed: int) -> bool:
        try:
            blob(32, size, seed)
        except TargetError:
            return False
        return True

    for start in many:
        assert start.target_seed == _independent_blob_seeds(campaign, start.trial, builds)
        a, b = blob_coefficients(start.target_seed)
        radius = size * (1.0 + np.cos(np.outer(theta, h)) @ a + np.sin(np.outer(theta, h)) @ b)
        assert radius.min() > 0.0
        points = blob(32, size, start.target_seed)
        assert np.hypot(points[:, 0], points[:, 1]).min() >= 0.05 * size
    for start in many[:3]:
        data = trial_scenario_dict(campaign, start, "correspondence-free")
        assert data["target"]["seed"] == start.target_seed
        scenario = scenario_from_dict(data)
        assert scenario.target.seed == start.target_seed
        contour = fsvs.config.targets.make_target(scenario.target)
        assert contour.shape == (32, 2) and np.isfinite(contour).all()
    # A seed whose blob cannot be built is skipped: the next candidate of the same
    # generator is taken (here every odd seed is refused).
    real = fsvs.config.targets.make_target

    def odd_seeds_fail(target: Any) -> Any:
        if target.seed % 2:
            raise TargetError("seed", "refused by the test")
        return real(target)

    monkeypatch.setattr(fsvs.config.targets, "make_target", odd_seeds_fail)
    skipping = sample_starts(campaign.with_trials(20))
    monkeypatch.undo()
    assert all(s.target_seed % 2 == 0 for s in skipping)
    assert [s.target_seed for s in skipping] == [
        _independent_blob_seeds(campaign, i, lambda s: s % 2 == 0 and builds(s)) for i in range(20)
    ]
    assert any(s.target_seed != t for s, t in zip(skipping, seeds))  # some were skipped
    # The seed is recorded in every run's row and in trials.csv, the same on a rerun;
    # the runs of one trial share it, and the simulation uses that blob.
    result = run_campaign(campaign, workers=1)
    assert [r["target_seed"] for r in result.trials] == [s for s in seeds[:3] for _ in range(2)]
    result.write(tmp_path / "a", plots=False)
    run_campaign(campaign, workers=1).write(tmp_path / "b", plots=False)
    columns = [[r["target_seed"] for r in read_csv(tmp_path / d / "trials.csv")] for d in "ab"]
    assert columns[0] == columns[1] == [str(s) for s in seeds[:3] for _ in range(2)]
    first = simulate(scenario_from_dict(trial_scenario_dict(campaign, many[0], "ibvs")))
    base = {**RANDOM_BLOBS, "target": {"n_points": 32, "sample_offset": 5}}  # the base's seed 3
    fixed = campaign_from_dict(base)
    assert sample_starts(fixed)[0].target_seed is None
    other_blob = simulate(
        scenario_from_dict(trial_scenario_dict(fixed, sample_starts(fixed)[0], "ibvs"))
    )
    np.testing.assert_array_equal(first.poses[0], other_blob.poses[0])  # the same start ...
    assert not np.allclose(first.points[0], other_blob.points[0])  # ... another blob
    # The built-in campaign draws a blob per trial.
    builtin = load_campaign("random-blobs-inplane180")
    assert builtin.random_blob_seed and builtin.trials == 300
    assert builtin.inplane_deg == (-180.0, 180.0) and builtin.methods == (
        "ibvs",
        "correspondence-free",
    )


# --------------------------------------------------------------------------------------------
# Command line and the built-in campaign
# --------------------------------------------------------------------------------------------


def test_cli_writes_the_five_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, SMALL)
    out = tmp_path / "out"
    assert (
        cli.main(["campaign", str(path), "--out", str(out), "--trials", "3", "--workers", "2"]) == 0
    )
    stdout = capsys.readouterr().out
    assert "small: 3 trials x 2 methods = 6 runs" in stdout and "(2 workers)" in stdout
    assert sorted(p.name for p in out.iterdir()) == sorted([*OUTPUTS, "trials.csv"])
    assert len(read_csv(out / "trials.csv")) == 6
    markdown = (out / "summary.md").read_text()
    assert "| method | runs | success |" in markdown and "| ibvs | 3 |" in markdown
    assert "over the **converged runs**" in markdown
    for png in ("success-vs-tilt.png", "success-vs-inplane.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_builtin_campaign() -> None:
    assert "tilt40-inplane120" in builtin_campaigns()
    path = builtin_campaign_path("tilt40-inplane120")
    data = read_scenario_dict(path)
    assert data["methods"] == ["ibvs", "correspondence-free", "moments", "pbvs"]
    assert data["trials"] == 1000
    # Validate it with the methods this build has (pbvs and moments may not be there yet).
    available = [m for m in data["methods"] if m in scenario_module.METHODS]
    campaign = campaign_from_dict({**data, "methods": available}, source=str(path))
    assert campaign.tilt_deg == (0.0, 40.0) and campaign.inplane_deg == (-120.0, 120.0)
    assert campaign.distance_m == (0.8, 1.3) and campaign.offset_m == (0.0, 0.0)
    assert campaign.base_data["max_iterations"] == 1500
    assert campaign.base_data["tolerance"] == 1e-5
    # At the nearest distance and the largest tilt the blob stays inside the 640x480 image.
    from fsvs.config.targets import make_target

    base = scenario_from_dict(campaign.base_data)
    points = make_target(base.target)
    target = np.column_stack([points, np.zeros(len(points))])
    camera = base.camera
    for azimuth in np.arange(0.0, 360.0, 15.0):
        for inplane in np.arange(-120.0, 121.0, 15.0):
            from fsvs.campaign import start_matrix

            cMo = rigid_inverse(start_matrix(40.0, azimuth, inplane, 0.8))
            in_camera = target @ cMo[:3, :3].T + cMo[:3, 3]
            u = camera.fx * in_camera[:, 0] / in_camera[:, 2] + camera.cx
            v = camera.fy * in_camera[:, 1] / in_camera[:, 2] + camera.cy
            assert (
                u.min() > 0 and u.max() < camera.width and v.min() > 0 and v.max() < camera.height
            )
    if available == data["methods"]:
        loaded = load_campaign("tilt40-inplane120")  # a built-in name works like a file
        assert loaded.methods == tuple(data["methods"])


def test_builtin_campaign_by_name_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = read_scenario_dict(builtin_campaign_path("tilt40-inplane120"))
    missing = [m for m in data["methods"] if m not in scenario_module.METHODS]
    code = cli.main(
        [
            "campaign",
            "tilt40-inplane120",
            "--trials",
            "1",
            "--workers",
            "1",
            "--out",
            str(tmp_path),
            "--no-plots",
        ]
    )
    if missing:  # the other methods have not landed in this build: a clear input error
        assert code == 2
        assert f"methods: unknown method '{missing[0]}'" in capsys.readouterr().err
    else:
        assert code == 0
        assert len(read_csv(tmp_path / "trials.csv")) == len(data["methods"])


def test_optional_names(tmp_path: Path) -> None:
    text = SMALL.replace('name = "small"\n', "")
    campaign: Optional[Any] = load_campaign(write(tmp_path, text, "my-campaign.toml"))
    assert campaign is not None and campaign.name == "my-campaign"


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (10, 10), (96, 100), (500, 1000), (1, 3)])
def test_wilson_interval_solves_its_defining_equation(k: int, n: int) -> None:
    """Each bound p0 solves (k/n - p0)^2 = z^2 p0 (1 - p0) / n (or is 0 or 1 at k = 0, n)."""
    from fsvs.campaign import wilson_interval

    z = 1.959964
    low, high = wilson_interval(k, n)
    assert 0.0 <= low <= k / n <= high <= 1.0
    for bound in (low, high):
        if bound in (0.0, 1.0) and k in (0, n):
            continue
        want = z * z * bound * (1 - bound) / n
        assert (k / n - bound) ** 2 == pytest.approx(want, rel=1e-9, abs=1e-12)
    if k == 0:
        assert low == 0.0 and high == pytest.approx(z * z / (n + z * z))
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_read_trials_gives_back_the_tables(tmp_path: Path) -> None:
    from fsvs.campaign import read_trials

    text = (
        SMALL.replace(
            'methods = ["ibvs", "correspondence-free"]',
            'methods = ["straight-line", "straight-line:true"]',
        )
        .replace("trials = 6", "trials = 4")
        .replace("tilt_deg = [0.0, 35.0]", "tilt_deg = [0.0, 20.0]")
    )
    text = text.replace("inplane_deg = [-150.0, 150.0]", "inplane_deg = [-60.0, 60.0]")
    text = text.replace("[0.0, 0.3]", "[0.0, 0.0]")
    campaign = load_campaign(write(tmp_path, text))
    result = run_campaign(campaign, workers=1)
    result.write(tmp_path, plots=False)
    again = read_trials(campaign, tmp_path / "trials.csv")
    assert again.markdown() == result.markdown()
    # the variant ran with the simulator's truth, the method without it, same starts
    rows = {(r["trial"], r["method"]): r for r in result.trials}
    for t in range(4):
        a, b = rows[(t, "straight-line")], rows[(t, "straight-line:true")]
        assert a["status"] == b["status"]
        assert abs(a["max_line_deviation_m"] - b["max_line_deviation_m"]) < 1e-6
    assert any(r["status"] == "converged" for r in result.trials)
