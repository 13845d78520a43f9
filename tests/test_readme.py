"""The README's API example runs as written and prints what its comments say."""

import contextlib
import io
import re
from pathlib import Path

import fsvs
import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_block() -> str:
    text = README.read_text()
    m = re.search(r"```python\n(.*?)```", text, re.S)
    assert m, "README has no python example"
    return m.group(1)


def test_readme_example_runs_and_matches_its_comments() -> None:
    out = io.StringIO()
    namespace: dict = {}
    with contextlib.redirect_stdout(out):
        exec(compile(_python_block(), str(README), "exec"), namespace)
    lines = out.getvalue().splitlines()
    assert lines[0].split()[0] == "17"
    assert lines[1] == "17"
    angles = np.array([float(x) for x in lines[2].strip("[] ").split()])
    np.testing.assert_allclose(angles, [-8.0, 5.0, -20.0], atol=0.01)
    v = namespace["v"]
    assert v.shape == (6,) and np.all(np.isfinite(v))
    shift, rms = lines[3].split()
    assert shift == "17" and float(rms) < 1e-12
    # the pose the comment promises: dMo @ inv(cMo), composed here with numpy
    dMo = fsvs.pose_to_matrix([0, 0, 1.0, 0, 0, 0])
    cMo = fsvs.pose_to_matrix([0.03, -0.02, 1.1, 8, -5, 20])
    np.testing.assert_allclose(namespace["cdMc"], dMo @ np.linalg.inv(cMo), atol=1e-9)


def test_readme_commands_are_marked_for_ci() -> None:
    text = README.read_text()
    for marker, cmd in (
        ("<!-- ci:demo -->", "pip install . && fsvs demo"),
        ("<!-- ci:test -->", 'pip install ".[test]" && pytest'),
    ):
        i = text.index(marker)
        block = text[i:].split("```")[1]
        assert block.strip().splitlines()[-1] == cmd
