"""Behaviour pinned: ``fsvs reproduce`` and a 200-trial campaign against stored files.

The restructuring of the servo core and of the Python package (one servo base,
layered subpackages) must not change what a user gets. These tests run the two
public commands exactly as a user does (``python -m fsvs ...``, no internal
module) and compare their outputs with the files stored in
``tests/data/behaviour/`` before the restructuring:

- ``reproduce.json``: for every run of ``fsvs reproduce``, its ``result.json``
  without the timing field, the final camera pose and every 25th camera position;
- ``random-shapes-inplane180-200.csv.gz``: ``trials.csv`` of
  ``fsvs campaign random-shapes-inplane180 --trials 200`` (six methods, four
  shapes, 1200 runs).

Text, statuses and iteration counts must be equal to the letter; a float may differ
from the stored one by at most 1e-9 of its magnitude (plus 1e-12 absolute), the
room that a reordering of floating-point sums leaves, not a change of behaviour.
Regenerate (only for an intended change of behaviour, said so in the commit):
``FSVS_WRITE_BEHAVIOUR=1 pytest tests/test_behaviour.py``.
"""

from __future__ import annotations

import csv
import gzip
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

DATA = Path(__file__).parent / "data" / "behaviour"
REPRODUCE = DATA / "reproduce.json"
CAMPAIGN = DATA / "random-shapes-inplane180-200.csv.gz"
WRITE = bool(os.environ.get("FSVS_WRITE_BEHAVIOUR"))
#: result.json keys not compared with the stored data: the timing measures the machine,
#: not the behaviour; "gain" (the gain as applied) was added after the data were stored
KEYS_NOT_PINNED = {"median_iteration_us", "gain"}
REL, ABS = 1e-9, 1e-12


def _fsvs(*args: str) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "fsvs", *args], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr


def _same(stored: Any, got: Any, where: str) -> None:
    """Equal to the letter, floats within REL/ABS; ``where`` names the first difference."""
    if isinstance(stored, dict):
        assert isinstance(got, dict) and set(stored) == set(got), (where, stored, got)
        for key in stored:
            _same(stored[key], got[key], f"{where}.{key}")
    elif isinstance(stored, list):
        assert isinstance(got, list) and len(stored) == len(got), (where, len(stored))
        for i, (a, b) in enumerate(zip(stored, got)):
            _same(a, b, f"{where}[{i}]")
    elif isinstance(stored, float) and not isinstance(got, bool):
        assert isinstance(got, (int, float)), (where, stored, got)
        if math.isnan(stored):
            assert math.isnan(got), (where, stored, got)
        else:
            assert abs(got - stored) <= REL * abs(stored) + ABS, (where, stored, got)
    else:
        assert stored == got, (where, stored, got)


def _reproduce_snapshot(out: Path) -> dict[str, Any]:
    runs: dict[str, Any] = {}
    for folder in sorted(p for p in out.iterdir() if (p / "result.json").exists()):
        result = json.loads((folder / "result.json").read_text())
        for key in KEYS_NOT_PINNED:
            result.pop(key, None)
        with np.load(folder / "trajectory.npz") as trajectory:
            poses = trajectory["poses"]
            positions = trajectory["camera_positions"]
            result["final_pose"] = poses[-1].tolist()
            result["camera_positions_every_25"] = positions[::25].tolist()
        runs[folder.name] = result
    return runs


def _robot_extra() -> bool:
    import importlib.util

    return all(importlib.util.find_spec(m) for m in ("pinocchio", "example_robot_data"))


def test_reproduce_is_unchanged(tmp_path: Path) -> None:
    _fsvs("reproduce", "--out", str(tmp_path), "--quiet")
    got = _reproduce_snapshot(tmp_path)
    if WRITE:
        assert _robot_extra(), "the stored runs include the arm's: install fsvs[robot] first"
        DATA.mkdir(parents=True, exist_ok=True)
        REPRODUCE.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
    stored = json.loads(REPRODUCE.read_text())
    if not _robot_extra():  # reproduce leaves the runs on an arm out (docs/robot.md)
        stored = {name: run for name, run in stored.items() if "robot" not in run}
    assert sorted(got) == sorted(stored)
    _same(stored, got, "reproduce")


def _rows(text: str) -> list[dict[str, Any]]:
    rows = []
    for row in csv.DictReader(io.StringIO(text)):
        parsed: dict[str, Any] = {}
        for key, value in row.items():
            try:
                parsed[key] = int(value)
            except ValueError:
                try:
                    parsed[key] = float(value)
                except ValueError:
                    parsed[key] = value
        rows.append(parsed)
    return rows


def test_campaign_trials_are_unchanged(tmp_path: Path) -> None:
    out = tmp_path / "campaign"
    _fsvs(
        "campaign",
        "random-shapes-inplane180",
        "--trials",
        "200",
        "--workers",
        "2",
        "--no-plots",
        "--quiet",
        "--out",
        str(out),
    )
    text = (out / "trials.csv").read_text()
    if WRITE:
        DATA.mkdir(parents=True, exist_ok=True)
        with open(CAMPAIGN, "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", mtime=0) as f:
            f.write(text.encode())
    with gzip.open(CAMPAIGN, "rt", newline="") as f:
        stored_text = f.read()
    assert text.splitlines()[0] == stored_text.splitlines()[0]
    stored, got = _rows(stored_text), _rows(text)
    assert len(stored) == len(got) == 1200
    for i, (a, b) in enumerate(zip(stored, got)):
        _same(a, b, f"trials.csv row {i + 2} ({a['trial']}, {a['method']})")


@pytest.mark.skipif(not CAMPAIGN.exists(), reason="no stored campaign")
def test_stored_campaign_is_the_full_matrix() -> None:
    """The stored file is what it says: 200 trials of the campaign's six methods."""
    with gzip.open(CAMPAIGN, "rt", newline="") as f:
        rows = _rows(f.read())
    methods = {r["method"] for r in rows}
    assert methods == {
        "straight-line",
        "straight-line:true",
        "pbvs",
        "pbvs:simulator",
        "ibvs",
        "correspondence-free",
    }
    assert sorted({r["trial"] for r in rows}) == list(range(200))
