"""The safety of the simulation loop, atomic results and determinism.

A run reports every stop in ``result.status`` (``converged``, ``max_iterations``,
``target_lost``, ``diverged``) and never raises once it has started, whatever the
law returns; results are written atomically; the same scenario and seed give the
same ``result.json`` (less ``median_iteration_us``) and ``trajectory.npz`` bit for
bit, in this process and in a fresh one. The simulator (python/fsvs/simulator.py)
is exercised from outside only: laws are wrapped, never patched inside.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

import fsvs
import numpy as np
import pytest
from conftest import scenario_with
from fsvs.config import scenario_from_dict
from fsvs.sim import STATUSES, Simulator, saturate, simulate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]

BASE: dict[str, Any] = {
    "name": "reliability",
    "method": "ibvs",
    "gain": 0.5,
    "dt": 0.04,
    "tolerance": 1e-6,
    "max_iterations": 60,
    "camera": {"fx": 800.0, "fy": 780.0, "cx": 320.0, "cy": 240.0, "width": 640, "height": 480},
    "target": {"shape": "blob", "seed": 3, "n_points": 32, "size": 0.08, "sample_offset": 7},
    "desired": {"cMo": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]},
    "start": {"cdMc": [0.03, -0.02, -0.1, 5.0, -4.0, 15.0]},
}
METHODS = ["ibvs", "fourier-ibvs", "correspondence-free", "straight-line", "path-following"]


def make(**changes: Any) -> dict[str, Any]:
    data = scenario_with(BASE, **changes)
    if data["method"] == "path-following" and "path" not in data:
        data["path"] = {"waypoints": [[0.02, -0.01, -0.06, 2.0, -2.0, 8.0]]}
    return data


class _Wrapped:
    """A law whose velocity goes through ``transform(v, call_number)``."""

    def __init__(self, law: Any, transform: Callable[[np.ndarray, int], Any]) -> None:
        self.law = law
        self.transform = transform
        self.calls = 0

    def __getattr__(self, name: str) -> Any:  # shift, reached, cosine, weights, ...
        return getattr(self.law, name)

    def velocity(self, *args: Any, **kwargs: Any) -> Any:
        self.calls += 1
        return self.transform(np.asarray(self.law.velocity(*args, **kwargs)), self.calls)


def run_with(transform: Callable[[np.ndarray, int], Any], **changes: Any) -> Any:
    sim = Simulator(scenario_from_dict(make(**changes)))
    sim.law = _Wrapped(sim.law, transform)
    return sim.run()


def after(n: int, value: Any) -> Callable[[np.ndarray, int], Any]:
    """The law's own velocity for the first n - 1 calls, then ``value``."""
    return lambda v, k: v if k < n else value


def assert_reported(result: Any) -> None:
    """A stop is in the result, with a JSON that has no NaN and arrays of one row per sample."""
    assert result.status in STATUSES, result.status
    assert result.stop_reason
    json.dumps(result.to_dict(), allow_nan=False)
    t = result.iterations + 1
    assert result.poses.shape == (t, 4, 4) and result.velocities.shape == (t, 6)
    assert result.errors.shape == (t,) and len(result.points) == t


# --------------------------------------------------------------------------
# stops are reported, never raised


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy overflow in the metrics
@pytest.mark.parametrize(
    ("value", "status", "reason"),
    [
        (np.full(6, np.nan), "diverged", "non-finite velocity"),
        (np.array([np.inf, 0, 0, 0, 0, 0]), "diverged", "non-finite velocity"),
        (np.array([1e300, 0, 0, 0, 0, 0]), "diverged", "non-finite pose or image points"),
        (np.array([0, 0, 1e300, 0, 0, 0]), "target_lost", "behind the camera"),
        (np.array([0, 0, 50.0, 0, 0, 0]), "target_lost", "behind the camera"),  # 2 m forward
        (np.array([0.0, 0, 0, 0, 40.0, 0]), "target_lost", ""),  # a 92-degree turn in a step
        (np.zeros(5), "diverged", "the core failed"),
        ("abc", "diverged", "the core failed"),
    ],
    ids=["nan", "inf", "1e300-lateral", "1e300-forward", "through-the-target", "turn", "5", "str"],
)
def test_any_velocity_mid_run_is_a_reported_stop(value, status, reason):
    result = run_with(after(5, value))
    assert_reported(result)
    assert result.status == status and reason in result.stop_reason, result.stop_reason
    assert result.iterations in (4, 5)


def test_a_huge_finite_angular_velocity_is_reported_not_raised():
    result = run_with(after(5, np.array([0, 0, 0, 1e8, 0, 0.0])))
    assert_reported(result)
    assert result.status == "diverged"


def test_the_divergence_factor_stops_an_explosive_run():
    # the law's velocity reversed and amplified: the error grows by ~1.2 per step from
    # a start 1 micrometre off the goal, past 1000x its initial value long before 200 steps
    result = run_with(
        lambda v, k: -5 * v, start={"cdMc": [1e-6, 0, 0, 0, 0, 0]}, max_iterations=2000
    )
    assert_reported(result)
    assert result.status == "diverged" and "above 1000" in result.stop_reason
    assert result.errors[-1] > 1e3 * result.errors[0]
    assert result.iterations < 200


def test_sustained_growth_stops_before_the_image_is_left():
    # reversed, slow: the error grows at every step; 200 growing steps stop the run
    result = run_with(
        lambda v, k: -0.05 * v, start={"cdMc": [0.002, 0, 0, 0, 0, 1.0]}, max_iterations=2000
    )
    assert_reported(result)
    assert result.status == "diverged" and "consecutive" in result.stop_reason
    assert np.all(np.diff(result.errors[-200:]) > 0)


def test_a_point_leaving_the_image_mid_run_is_target_lost():
    # a constant lateral velocity: the target drifts out of the image
    result = run_with(after(3, np.array([0.5, 0, 0, 0, 0, 0.0])), max_iterations=400)
    assert_reported(result)
    assert result.status == "target_lost" and "outside the image" in result.stop_reason
    assert result.iterations > 3


@pytest.mark.parametrize("method", METHODS)
def test_saturation_scales_the_whole_screw_for_every_method(method):
    limits = (0.02, 0.1)
    sim = Simulator(scenario_from_dict(make(method=method, max_velocity=list(limits))))
    saturated = 0
    for _ in range(15):
        rec = sim.step()
        raw, applied = rec.raw_velocity, rec.velocity
        ratio = max(np.linalg.norm(raw[:3]) / limits[0], np.linalg.norm(raw[3:]) / limits[1])
        assert np.linalg.norm(applied[:3]) <= limits[0] * (1 + 1e-12)
        assert np.linalg.norm(applied[3:]) <= limits[1] * (1 + 1e-12)
        if ratio > 1:
            saturated += 1
            np.testing.assert_allclose(applied * ratio, raw, rtol=1e-12, atol=0)  # direction
        else:
            assert np.array_equal(applied, raw)
    assert saturated > 0, "the limits never bit: the test does not test saturation"


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_saturation_of_a_non_finite_screw_is_non_finite():
    """saturate never turns garbage into a plausible velocity (the run then stops)."""
    for v in ([np.nan, 0, 0, 0, 0, 0], [0, 0, 0, np.inf, 0, 0]):
        assert not np.all(np.isfinite(saturate(v, (0.1, 0.1))))
    result = run_with(after(3, np.array([0, 0, 0, np.inf, 0, 0])), max_velocity=[0.1, 0.1])
    assert result.status == "diverged" and "non-finite velocity" in result.stop_reason


@settings(
    max_examples=25,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    method=st.sampled_from(METHODS),
    start=st.tuples(
        st.floats(-0.1, 0.1),
        st.floats(-0.1, 0.1),
        st.floats(-0.4, 0.3),
        st.floats(-30, 30),
        st.floats(-30, 30),
        st.floats(-180, 180),
    ),
    gain=st.sampled_from([0.05, 0.5, 5.0, 40.0]),
    depth=st.sampled_from(["desired", "true", 0.3, 3.0]),
    sigma=st.sampled_from([0.0, 0.5, 5.0]),
    saturation=st.sampled_from([None, [0.05, 0.2]]),
)
def test_random_scenarios_always_end_with_a_reported_status(
    method, start, gain, depth, sigma, saturation
):
    data = make(
        method=method,
        start={"cdMc": list(start)},
        gain=gain,
        max_iterations=25,
        noise={"pixel_sigma": sigma},
        seed=1,
    )
    if method not in ("straight-line", "path-following"):
        data["depth"] = depth
    if saturation is not None:
        data["max_velocity"] = saturation
    try:
        scenario = scenario_from_dict(data)
        sim = Simulator(scenario)
    except fsvs.ScenarioError:
        return  # invalid input is rejected before the run, with the key that is wrong
    result = sim.run()
    assert_reported(result)
    if result.status == "converged":
        assert result.final_feature_rms < 1e-6


# --------------------------------------------------------------------------
# atomic results


def _listing(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


def test_results_are_complete_when_they_appear(tmp_path, monkeypatch):
    """Every os.replace moves a complete file into place (a reader never sees a part)."""
    result = simulate(scenario_from_dict(make(method="correspondence-free", max_iterations=20)))
    real_replace = os.replace
    seen: list[str] = []

    def checking_replace(src, dst):
        name = Path(dst).name
        if name == "result.json":
            json.loads(Path(src).read_text())
        else:
            with np.load(src) as npz:
                assert np.array_equal(npz["poses"], result.poses)
        assert Path(src).parent == Path(dst).parent  # same file system: rename is atomic
        seen.append(name)
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", checking_replace)
    result.save(tmp_path)
    assert seen == ["trajectory.npz", "result.json"]  # the JSON last, as the commit marker
    assert _listing(tmp_path) == ["result.json", "trajectory.npz"]


def test_a_failed_write_leaves_the_previous_result_and_no_temporary_file(tmp_path, monkeypatch):
    first = simulate(scenario_from_dict(make(max_iterations=10)))
    first.save(tmp_path)
    before = (tmp_path / "trajectory.npz").read_bytes()
    second = simulate(scenario_from_dict(make(max_iterations=12)))

    def broken_savez(file, **arrays):
        file.write(b"PK\x03\x04 partial")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken_savez)
    with pytest.raises(OSError, match="disk full"):
        second.save(tmp_path)
    assert (tmp_path / "trajectory.npz").read_bytes() == before  # the old one, whole
    assert _listing(tmp_path) == ["result.json", "trajectory.npz"]  # no .tmp left
    json.loads((tmp_path / "result.json").read_text())


def test_a_failed_write_never_pairs_a_new_json_with_an_old_trajectory(tmp_path, monkeypatch):
    simulate(scenario_from_dict(make(max_iterations=10))).save(tmp_path)
    second = simulate(scenario_from_dict(make(max_iterations=12)))

    def broken_savez(file, **arrays):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken_savez)
    with pytest.raises(OSError):
        second.save(tmp_path)
    iterations = json.loads((tmp_path / "result.json").read_text())["iterations"]
    with np.load(tmp_path / "trajectory.npz") as npz:
        assert len(npz["poses"]) == iterations + 1


# --------------------------------------------------------------------------
# determinism


def _scenario(method: str) -> dict[str, Any]:
    return make(method=method, max_iterations=40, noise={"pixel_sigma": 0.7}, seed=11)


def _json_without_timing(path: Path) -> dict[str, Any]:
    data = json.loads(path.read_text())
    data.pop("median_iteration_us")
    return data


@pytest.mark.parametrize("method", METHODS)
def test_same_scenario_and_seed_give_identical_results(method, tmp_path):
    a = simulate(scenario_from_dict(_scenario(method)))
    b = simulate(scenario_from_dict(_scenario(method)))
    arrays_a, arrays_b = a.arrays(), b.arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        x, y = arrays_a[key], arrays_b[key]
        assert x.dtype == y.dtype and x.shape == y.shape, key
        assert x.tobytes() == y.tobytes(), key  # bit for bit (NaN patterns included)
    a.save(tmp_path / "a")
    b.save(tmp_path / "b")
    assert _json_without_timing(tmp_path / "a" / "result.json") == _json_without_timing(
        tmp_path / "b" / "result.json"
    )
    other = simulate(scenario_from_dict({**_scenario(method), "seed": 12}))
    assert not np.array_equal(other.points, a.points)  # the seed matters


def _strip_timing_line(text: str) -> str:
    return "\n".join(line for line in text.splitlines() if "median_iteration_us" not in line)


def _wait_for_a_new_zip_second() -> None:
    """Zip entries carry a modification time with a 2-second resolution: move past one."""
    start = math.floor(time.time() / 2)
    while math.floor(time.time() / 2) == start:
        time.sleep(0.05)


def test_result_files_are_identical_bit_for_bit_in_a_fresh_process(tmp_path):
    """`fsvs run FILE` twice, in two interpreters: result.json equal as text except the
    timing line, and the trajectory arrays equal bit for bit."""
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        'name = "det"\nmethod = "correspondence-free"\nmax_iterations = 30\nseed = 4\n'
        "[camera]\nfx = 800.0\nfy = 800.0\ncx = 320.0\ncy = 240.0\nwidth = 640\nheight = 480\n"
        '[target]\nshape = "blob"\nn_points = 32\nsize = 0.08\nsample_offset = 5\n'
        "[desired]\ncMo = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]\n"
        "[start]\ncdMc = [0.03, -0.02, -0.1, 5.0, -4.0, 15.0]\n"
        "[noise]\npixel_sigma = 0.5\n"
    )
    outs = []
    for run in ("a", "b"):
        out = tmp_path / run
        proc = subprocess.run(
            [sys.executable, "-m", "fsvs", "run", str(scenario), "--out", str(out)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=300,
            env={**os.environ, "PYTHONHASHSEED": "1" if run == "a" else "2"},
        )
        assert proc.returncode in (0, 1), proc.stderr[-2000:]
        outs.append(out)
    a, b = outs
    text_a = (a / "result.json").read_text()
    text_b = (b / "result.json").read_text()
    assert _strip_timing_line(text_a) == _strip_timing_line(text_b)
    with np.load(a / "trajectory.npz") as na, np.load(b / "trajectory.npz") as nb:
        assert sorted(na.files) == sorted(nb.files)
        for key in na.files:
            assert na[key].dtype == nb[key].dtype and na[key].tobytes() == nb[key].tobytes(), key


def test_trajectory_npz_files_are_identical_bytes(tmp_path):
    """Two saves of one result, in different seconds, are the same bytes (numpy >= 2 writes
    zip entries with a fixed 1980-01-01 time stamp; an older numpy stamps the wall clock)."""
    result = simulate(scenario_from_dict(_scenario("ibvs")))
    result.save(tmp_path / "a")
    _wait_for_a_new_zip_second()
    result.save(tmp_path / "b")
    assert (tmp_path / "a" / "trajectory.npz").read_bytes() == (
        tmp_path / "b" / "trajectory.npz"
    ).read_bytes()
