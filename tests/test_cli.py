"""The ``fsvs`` command line end to end, in temporary folders."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fsvs import cli
from fsvs.config import builtin_scenario_path, builtin_scenarios, load_scenario

SCENARIO = """
name = "cli-small"
method = "correspondence-free"
gain = 0.8
tolerance = 1e-6
max_iterations = 1500

[camera]
fx = 800.0
fy = 800.0
cx = 320.0
cy = 240.0
width = 640
height = 480

[target]
shape = "blob"
seed = 3
n_points = 40
size = 0.08
sample_offset = 9

[desired]
cMo = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]

[start]
cdMc = [0.02, 0.01, -0.05, 3.0, -2.0, 10.0]
"""

FIGURES = ["camera_path.png", "error.png", "image_plane.png", "shift.png", "summary.png"]


def write(tmp_path: Path, text: str, name: str = "scenario.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_run_writes_results_and_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, SCENARIO)
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert "cli-small (correspondence-free): converged after" in stdout
    assert "shift                true 9, first" in stdout and "final 9" in stdout
    assert "final pose error" in stdout and "path length" in stdout
    data = json.loads((out / "result.json").read_text())
    assert data["status"] == "converged" and data["shift"]["final"] == 9
    with np.load(out / "trajectory.npz") as npz:
        assert npz["poses"].shape == (data["iterations"] + 1, 4, 4)
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["result.json", "trajectory.npz", "velocity.png", *FIGURES])
    for figure in FIGURES:
        assert (out / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_not_converged_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, SCENARIO.replace("max_iterations = 1500", "max_iterations = 3"))
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-plots", "--quiet"]) == 1
    assert capsys.readouterr().out == ""
    assert sorted(p.name for p in out.iterdir()) == ["result.json", "trajectory.npz"]
    assert json.loads((out / "result.json").read_text())["status"] == "max_iterations"


def test_run_default_out_dir(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, SCENARIO.replace("max_iterations = 1500", "max_iterations = 2"))
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", str(path), "--no-plots"]) == 1
    assert (tmp_path / "out" / "cli-small" / "result.json").exists()
    assert "max_iterations after 2 iterations" in capsys.readouterr().out


BAD = [
    ("fx = 800.0", "fx = 0.0", "camera.fx", "positive focal length"),
    ("width = 640", "width = 640.5", "camera.width", "integer"),
    ("n_points = 40", "n_points = 4", "target.n_points", ">= 8"),
    ("gain = 0.8", "gain = -1.0", "gain", "positive gain"),
    ("gain = 0.8", "gian = 0.8", "gian", "did you mean 'gain'"),
    ('method = "correspondence-free"', 'method = "magic"', "method", "expected one of"),
    ('shape = "blob"', 'shape = "heart"', "target.shape", "expected one of"),
    ("[start]", "[start]\ncMo = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]", "start", "got both"),
    ("[desired]", "[desired]\ncdMc = [0, 0, 0, 0, 0, 0]", "desired.cdMc", "unknown key"),
    ("tolerance = 1e-6", "tolerance = 0", "tolerance", "positive"),
    ("max_iterations = 1500", "max_iterations = 0", "max_iterations", ">= 1"),
    ("[desired]", "[noise]\npixel_sigma = -2.0\n[desired]", "noise.pixel_sigma", "non-negative"),
    ("[desired]", "[path]\nwaypoints = []\n[desired]", "path", "path-following"),
    ("cMo = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]", "cMo = [0.0, 1.0]", "desired.cMo", "6 numbers"),
    ("cMo = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]", "cMo = [0.9, 0, 1, 0, 0, 0]", "desired.cMo", "image"),
    ("[desired]", '[image]\nerror = "x"\n[desired]', "image", "only allowed with features"),
    ("gain = 0.8", 'interaction = "mean"\nshift_method = "fft"', "shift_method", "'phase'"),
]


@pytest.mark.parametrize(
    ("old", "new", "key", "fragment"), BAD, ids=[f"{b[2]}-{i}" for i, b in enumerate(BAD)]
)
def test_invalid_files_exit_2_naming_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, key: str, fragment: str
) -> None:
    assert old in SCENARIO
    path = write(tmp_path, SCENARIO.replace(old, new, 1), "bad.toml")
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    err = captured.err
    assert err.startswith(f"fsvs: error: {path}: {key}: "), err
    assert fragment in err and "Traceback" not in err
    assert err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_missing_and_broken_files_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nope.toml"
    assert cli.main(["run", str(missing)]) == 2
    assert capsys.readouterr().err == f"fsvs: error: {missing}: no such file\n"
    broken = write(tmp_path, "name = [\n", "broken.toml")
    assert cli.main(["run", str(broken)]) == 2
    assert capsys.readouterr().err.startswith(f"fsvs: error: {broken}: invalid TOML")


def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main([]) == 2
    assert cli.main(["frobnicate"]) == 2
    assert cli.main(["run"]) == 2
    capsys.readouterr()
    assert cli.main(["--help"]) == 0
    assert "reproduce" in capsys.readouterr().out


def test_list_and_show(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["list"]) == 0
    listing = capsys.readouterr().out.splitlines()
    from fsvs.campaign import builtin_campaign_path, builtin_campaigns

    assert [line.split()[0] for line in listing] == builtin_scenarios() + builtin_campaigns()
    assert any("correspondence-free" in line for line in listing)
    assert listing[-1].split()[1] == "campaign"
    assert cli.main(["show", "tilt40-inplane120"]) == 0
    assert capsys.readouterr().out == builtin_campaign_path("tilt40-inplane120").read_text()
    assert cli.main(["show", "paper-fig2-straight-line-5dof"]) == 0
    shown = capsys.readouterr().out
    assert shown == builtin_scenario_path("paper-fig2-straight-line-5dof").read_text()
    assert cli.main(["show", "nope"]) == 2
    assert "no built-in scenario" in capsys.readouterr().err


def test_demo(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert cli.main(["demo", "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert "paper-fig5-correspondence-free (correspondence-free): converged" in stdout
    assert "true 20" in stdout and "final 20" in stdout
    assert f"figures: {out / 'summary.png'}" in stdout
    for figure in FIGURES:
        assert (out / figure).exists()


def test_python_dash_m(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "fsvs", "list"],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert "paper-fig5-correspondence-free" in done.stdout


@pytest.mark.skipif(
    not os.environ.get("FSVS_SLOW_TESTS"), reason="slow: set FSVS_SLOW_TESTS=1 to run"
)
def test_reproduce(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "repro"
    code = cli.main(["reproduce", "--out", str(out), "--quiet"])
    report = (out / "REPORT.md").read_text()
    required = []  # the paper's methods without pixel noise must converge (IBVS
    # baselines and noisy runs are reported, not required: see _cmd_reproduce)
    for name in builtin_scenarios():
        assert (out / name / "summary.png").exists()
        data = json.loads((out / name / "result.json").read_text())
        scenario = load_scenario(builtin_scenario_path(name))
        if scenario.method != "ibvs" and scenario.pixel_sigma == 0.0:
            required.append(data["status"])
        assert f"| [{name}]({name}/summary.png) | {data['method']} | {data['status']} |" in report
    assert required and all(s == "converged" for s in required), required
    assert code == 0
    for extra in ("paper-fig4-path-following--ibvs", "paper-fig5-correspondence-free--ibvs"):
        assert json.loads((out / extra / "result.json").read_text())["method"] == "ibvs"
    for figure in ("compare-fig2-fig3.png", "compare-fig4.png", "compare-fig5.png"):
        assert (out / figure).exists() and figure in report
    # Figs. 2 and 4 without correspondences: the estimated runs converge like the true ones
    assert "## Without correspondences (Figs. 2 and 4)" in report
    for name in cli.CORRESPONDENCE_FREE_RUNS:
        for suffix in ("true", "offset", "image"):
            data = json.loads((out / f"{name}--{suffix}" / "result.json").read_text())
            assert data["status"] == "converged", (name, suffix)
            assert data["final_translation_error_m"] < 2e-3
            if "waypoints" in data:
                assert data["waypoints"]["reached"] == data["waypoints"]["total"]
                assert data["waypoints"]["max_path_deviation_m"] < 0.015


def test_version_prints_the_package_version(capsys: pytest.CaptureFixture[str]) -> None:
    import fsvs

    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"fsvs {fsvs.__version__}"


def test_run_takes_a_builtin_scenario_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    name = builtin_scenarios()[0]
    code = cli.main(["run", name, "--out", str(tmp_path / "o"), "--no-plots", "--quiet"])
    assert code in (0, 1)
    result = json.loads((tmp_path / "o" / "result.json").read_text())
    assert result["name"] == name


@pytest.mark.parametrize("name", ["../../x", "/abs/dir", "a/b", "..", "a\\\\b", "nul\\u0000byte"])
def test_scenario_name_cannot_leave_the_output_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    f = write(
        tmp_path, SCENARIO.replace('name = "cli-small"', f"name = {json.dumps(name)}"), "s.toml"
    )
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert cli.main(["run", str(f), "--no-plots", "--quiet"]) == 2
    finally:
        os.chdir(cwd)
    err = capsys.readouterr().err
    assert "name" in err and "plain name" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_results_follow_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        path = write(tmp_path, SCENARIO)
        assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-plots"]) == 0
    finally:
        os.umask(old)
    for f in ("result.json", "trajectory.npz"):
        assert (tmp_path / "o" / f).stat().st_mode & 0o777 == 0o640, f


def test_list_into_a_closed_pipe_is_quiet() -> None:
    """`fsvs list | head -1`: the reader has gone before the listing is written (here
    deterministically: the pipe's read end is closed before the command starts)."""
    entry = "import sys; from fsvs.cli import main; sys.exit(main())"
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(
            [sys.executable, "-c", entry, "list"],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            check=False,
        )
    finally:
        os.close(write_end)
    assert proc.returncode == 0, proc.stderr
    assert "Broken pipe" not in proc.stderr and "Traceback" not in proc.stderr
    assert "Exception ignored" not in proc.stderr
