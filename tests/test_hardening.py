"""Hostile inputs that used to pass validation and then crash or mislead (issue 17).

Each test here failed before its fix. The command line is driven as a user drives
it (``python -m fsvs ...`` in a subprocess: the exit code and stderr are what a
user sees); the Python API through the public ``fsvs`` names only. The rules and
bounds are documented in ``docs/scenarios.md`` and ``docs/reliability.md``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import fsvs_cli

BASE = "paper-fig5-correspondence-free"
IMAGE_BASE = "paper-fig2-straight-line-5dof"


def builtin_text(name: str) -> str:
    done = fsvs_cli("show", name)
    assert done.returncode == 0, done.stderr
    return done.stdout


def edited(tmp_path: Path, base: str, *edits: tuple[str, str], extra: str = "") -> Path:
    text = builtin_text(base)
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "case.toml"
    path.write_text(text + extra)
    return path


def assert_exit_2_naming(done: subprocess.CompletedProcess[str], key: str) -> None:
    assert done.returncode == 2, (done.returncode, done.stderr[-2000:])
    assert "Traceback" not in done.stderr, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("fsvs: error: "), lines[0]
    assert f": {key}: " in lines[0], (key, lines[0])


# --------------------------------------------------------------------------
# scenario values that passed validation and then raised from the core


IMAGE = 'features = "image"\n'

SCENARIO_CASES = [
    ("size-huge", BASE, [("size = 0.08", "size = 1e300")], "", "target.size"),
    ("size-tiny", BASE, [("size = 0.08", "size = 1e-300")], "", "target.size"),
    (
        "rotation-huge",
        BASE,
        [("cdMc = [0.05, 0.03, -0.15, 12.0", "cdMc = [0.05, 0.03, -0.15, 1e300")],
        "",
        "start.cdMc",
    ),
    ("depth-tiny", BASE, [("cMo = [0.0, 0.0, 1.0", "cMo = [0.0, 0.0, 1e-300")], "", "desired.cMo"),
    ("depth-huge", BASE, [("cMo = [0.0, 0.0, 1.0", "cMo = [0.0, 0.0, 1e300")], "", "desired.cMo"),
    ("n-points", BASE, [("n_points = 100", "n_points = 1000000000")], "", "target.n_points"),
    (
        "max-iterations",
        BASE,
        [("max_iterations = 3000", "max_iterations = 1000000000000")],
        "",
        "max_iterations",
    ),
    (
        "blur",
        IMAGE_BASE,
        [("tolerance = 1e-6\n", "tolerance = 1e-6\n" + IMAGE)],
        "\n[image]\nblur_sigma = 1e6\n",
        "image.blur_sigma",
    ),
    (
        "smooth",
        IMAGE_BASE,
        [("tolerance = 1e-6\n", "tolerance = 1e-6\n" + IMAGE)],
        "\n[image]\nsmooth_sigma = 1e6\n",
        "image.smooth_sigma",
    ),
    (
        "huge-camera",
        IMAGE_BASE,
        [
            ("tolerance = 1e-6\n", "tolerance = 1e-6\n" + IMAGE),
            ("width = 640", "width = 100000"),
            ("height = 480", "height = 100000"),
        ],
        "",
        "camera",
    ),
]


@pytest.mark.parametrize(
    ("base", "edits", "extra", "key"),
    [pytest.param(*c[1:], id=c[0]) for c in SCENARIO_CASES],
)
def test_absurd_scenario_values_exit_2_naming_the_key(
    tmp_path: Path, base: str, edits: list[tuple[str, str]], extra: str, key: str
) -> None:
    path = edited(tmp_path, base, *edits, extra=extra)
    done = fsvs_cli("run", str(path), "--out", str(tmp_path / "out"), "--no-plots", "--quiet")
    assert_exit_2_naming(done, key)
    assert str(path) in done.stderr


def test_a_utf8_bom_is_read_like_the_file_without_it(tmp_path: Path) -> None:
    text = builtin_text(BASE).replace("max_iterations = 3000", "max_iterations = 5")
    plain, bom = tmp_path / "plain.toml", tmp_path / "bom.toml"
    plain.write_text(text)
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    outs = []
    for path in (plain, bom):
        done = fsvs_cli("run", str(path), "--out", str(tmp_path / path.stem), "--no-plots")
        assert done.returncode in (0, 1), done.stderr
        result = json.loads((tmp_path / path.stem / "result.json").read_text())
        result.pop("median_iteration_us")  # the machine's timing
        outs.append(result)
    assert outs[0] == outs[1]


# --------------------------------------------------------------------------
# the image commands


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("cv2")
    out = tmp_path_factory.mktemp("rendered")
    done = fsvs_cli("render", IMAGE_BASE, "--out", str(out))
    assert done.returncode == 0, done.stderr
    return out


@pytest.mark.parametrize(
    ("option", "value"), [("--n-points", "100000000"), ("--smooth", "1e6"), ("--smooth", "1e300")]
)
def test_velocity_bounds_exit_2_naming_the_option(rendered: Path, option: str, value: str) -> None:
    done = fsvs_cli(
        "velocity",
        "--camera",
        str(rendered / "camera.toml"),
        "--desired",
        str(rendered / "desired.png"),
        str(rendered / "start.png"),
        option,
        value,
    )
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert done.stderr.startswith(f"fsvs: error: {option}: "), done.stderr


@pytest.mark.parametrize("role", ["camera", "desired", "current"])
def test_a_directory_given_as_a_file_is_called_a_directory(
    rendered: Path, tmp_path: Path, role: str
) -> None:
    paths = {
        "camera": str(rendered / "camera.toml"),
        "desired": str(rendered / "desired.png"),
        "current": str(rendered / "start.png"),
    }
    paths[role] = str(tmp_path)
    done = fsvs_cli(
        "velocity", "--camera", paths["camera"], "--desired", paths["desired"], paths["current"]
    )
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert f"{tmp_path}: is a directory" in done.stderr, done.stderr


def test_track_out_a_directory_names_it(rendered: Path, tmp_path: Path) -> None:
    video = rendered / "video"
    video.mkdir(exist_ok=True)
    import cv2

    for i in range(3):
        image = cv2.imread(str(rendered / "start.png"), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(video / f"frame{i:03d}.png"), image)
    done = fsvs_cli(
        "track",
        "--camera",
        str(rendered / "camera.toml"),
        "--desired",
        str(rendered / "desired.png"),
        str(video / "frame%03d.png"),
        "--out",
        str(tmp_path),
    )
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert ".tmp" not in done.stderr, done.stderr
    assert f"--out {tmp_path}: is a directory" in done.stderr, done.stderr


def test_a_16_bit_png_is_read_at_full_depth(rendered: Path, tmp_path: Path) -> None:
    """12-bit data in a 16-bit PNG (a machine-vision camera's output): the same velocity
    as the 8-bit image it was made from, not "no contrast"."""
    import cv2

    paths = {}
    for name in ("desired", "start"):
        image = cv2.imread(str(rendered / f"{name}.png"), cv2.IMREAD_UNCHANGED)
        assert image.dtype == np.uint8
        deep = (image.astype(np.uint16) * 16).astype(np.uint16)  # 12-bit values
        paths[name] = tmp_path / f"{name}16.png"
        cv2.imwrite(str(paths[name]), deep)
        assert cv2.imread(str(paths[name]), cv2.IMREAD_UNCHANGED).dtype == np.uint16

    def velocity(desired: Path, current: Path) -> Any:
        done = fsvs_cli(
            "velocity", "--camera", str(rendered / "camera.toml"), "--desired", str(desired),
            str(current),
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        import json

        return np.array(json.loads(done.stdout)["velocity"])

    eight = velocity(rendered / "desired.png", rendered / "start.png")
    sixteen = velocity(paths["desired"], paths["start"])
    np.testing.assert_allclose(sixteen, eight, rtol=0.0, atol=1e-9)


# --------------------------------------------------------------------------
# Ctrl-C


def _interrupt(
    args: list[str], wait_for: Path, cwd: Path, settle: float = 1.0
) -> subprocess.CompletedProcess[str]:
    # Ctrl-C as a terminal sends it: the child starts with SIGINT's default action even
    # when this test runs in a background job (where the shell ignores SIGINT, and a
    # child inherits that, as `fsvs` started with `&` would)
    proc = subprocess.Popen(
        [sys.executable, "-m", "fsvs", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while not wait_for.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(settle)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.mark.skipif(os.name != "posix", reason="SIGINT")
def test_ctrl_c_in_run_exits_130_with_one_line(tmp_path: Path) -> None:
    path = edited(
        tmp_path,
        "paper-fig5-noise",
        ("max_iterations = 3000", "max_iterations = 1000000"),
    )
    # interrupted in the loop (the imports take about 0.6 s on an idle machine)
    done = _interrupt(
        ["run", str(path), "--out", "out", "--no-plots"], tmp_path, tmp_path, settle=3.0
    )
    assert done.returncode == 130, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    assert done.stderr.strip().splitlines()[-1] == "fsvs: interrupted", done.stderr[-500:]


@pytest.mark.skipif(os.name != "posix", reason="SIGINT")
def test_ctrl_c_in_campaign_keeps_finished_runs_and_resume_completes_them(
    tmp_path: Path,
) -> None:
    args = ["campaign", "tilt40-inplane120", "--trials", "12", "--no-plots", "--quiet"]
    whole = fsvs_cli(*args, "--workers", "1", "--out", str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    out = tmp_path / "cut"
    done = _interrupt(
        [*args, "--workers", "1", "--out", str(out)], out / "trials.partial.jsonl", tmp_path
    )
    assert done.returncode == 130, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    assert "--resume" in done.stderr  # says how to continue
    kept = (out / "trials.partial.jsonl").read_text().splitlines()
    assert 2 <= len(kept) < 1 + 12 * 4, len(kept)  # a header and some, not all, runs
    resumed = fsvs_cli(*args, "--workers", "1", "--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    for name in ("trials.csv", "summary.csv", "summary.md"):
        assert (out / name).read_text() == (tmp_path / "whole" / name).read_text(), name
    assert not (out / "trials.partial.jsonl").exists()
