"""Resource limits (issue 17): an allocation the machine refuses is a ``MemoryError``,
never an abort of the interpreter.

Each test runs a child interpreter (the limit would otherwise bind the test runner)
that builds its inputs first, then lowers its address-space limit to what it uses
plus a small budget and calls the entry points; the numpy inputs are allocated
before the limit, so what fails is the fsvs call (its message says "cannot
allocate", numpy's would say "Unable to allocate"). Rules: ``docs/reliability.md``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="needs RLIMIT_AS and /proc/self/status"
)

_CHILD = textwrap.dedent(
    """
    import json, resource, sys
    import numpy as np
    import fsvs

    def vm_bytes():
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
        raise RuntimeError("no VmSize")

    n = 2_000_000
    t = 2 * np.pi * np.arange(n) / n
    r = 1 + 0.1 * np.cos(2 * t) + 0.08 * np.sin(3 * t)
    D = 0.1 * np.column_stack([r * np.cos(t), r * np.sin(t)]) + 0.01
    C = np.ascontiguousarray(np.roll(D, 7, axis=0) * 1.02)
    SMALL = np.ascontiguousarray(D[::10000])
    IMAGE = np.full((8192, 8192), 200, np.uint8)
    IMAGE[2000:6000, 2000:6000] = 40
    reg = fsvs.ContourRegistration(SMALL)
    square = np.array([[10.0, 10.0], [16000.0, 10.0], [16000.0, 16000.0], [10.0, 16000.0]])
    calls = {
        "IBVS": lambda: fsvs.IBVS(D, 1.0),
        "FourierIBVS": lambda: fsvs.FourierIBVS(D, 1.0),
        "CorrespondenceFreeIBVS": lambda: fsvs.CorrespondenceFreeIBVS(D, 1.0),
        "NormalContourIBVS": lambda: fsvs.NormalContourIBVS(D, 1.0),
        "StraightLineServo": lambda: fsvs.StraightLineServo(D, 1.0),
        "PathFollowingServo": lambda: fsvs.PathFollowingServo(D, 1.0, np.eye(4)[None]),
        "ContourRegistration": lambda: fsvs.ContourRegistration(D),
        "ContourRegistration.register": lambda: reg.register(C),
        "register_contours": lambda: fsvs.register_contours(C, D),
        "estimate_rotation": lambda: fsvs.estimate_rotation(C, D),
        "estimate_shift": lambda: fsvs.estimate_shift(C, D),
        "shift_scores": lambda: fsvs.shift_scores(C, D),
        "fourier_descriptors": lambda: fsvs.fourier_descriptors(D),
        "fractional_shift": lambda: fsvs.fractional_shift(D, 0.5),
        "resample_contour": lambda: fsvs.resample_contour(SMALL, 1 << 24),
        "interaction_matrix": lambda: fsvs.interaction_matrix(D, 1.0),
        "render_polygons": lambda: fsvs.render_polygons([square], 16384, 16384, blur_sigma=1.0),
        "contour_outline": lambda: fsvs.contour_outline(IMAGE, smooth_sigma=1.0),
    }
    budget = int(sys.argv[1]) << 20
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    out = {}
    for name, call in calls.items():
        resource.setrlimit(resource.RLIMIT_AS, (vm_bytes() + budget, hard))
        try:
            call()
            out[name] = ["ok"]
        except MemoryError as e:
            out[name] = ["MemoryError", str(e), getattr(e, "parameter", None)]
        finally:
            resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
    print(json.dumps(out))
    """
)

# the argument (or output) each call's MemoryError names
_NAMES = {
    "IBVS": {"desired"},
    "FourierIBVS": {"desired"},
    "CorrespondenceFreeIBVS": {"desired"},
    "NormalContourIBVS": {"desired"},
    "StraightLineServo": {"desired"},
    "PathFollowingServo": {"desired"},
    "ContourRegistration": {"desired"},
    "ContourRegistration.register": {"current"},
    "register_contours": {"current", "desired"},
    "estimate_rotation": {"current", "desired"},
    "estimate_shift": {"current", "desired"},
    "shift_scores": {"current", "desired"},
    "fourier_descriptors": {"points"},
    "fractional_shift": {"points"},
    "resample_contour": {"n", "result"},
    "interaction_matrix": {"points", "result"},
    "render_polygons": {"size"},
    "contour_outline": {"image"},
}


def test_a_refused_allocation_is_a_memory_error_naming_the_argument() -> None:
    # 100 MiB of address space beyond what the child holds: every call needs more
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, "100"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "memory allocation of" not in done.stderr, done.stderr[-3000:]
    results = json.loads(done.stdout.strip().splitlines()[-1])
    assert set(results) == set(_NAMES)
    for name, got in results.items():
        assert got[0] == "MemoryError", (name, got)
        _, message, parameter = got
        assert parameter in _NAMES[name], (name, got)
        assert message.startswith(f"{parameter}: cannot allocate "), (name, got)
        assert "bytes" in message, (name, got)


# Long core calls and Ctrl-C: each call below runs for seconds (measured worst cases in
# docs/reliability.md); the child reports when it starts, the test sends SIGINT 0.3 s
# later, and the call must stop with KeyboardInterrupt within a second.
_LONG = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    import fsvs

    which = sys.argv[1]
    n = 16384
    t = 2 * np.pi * np.arange(n) / n
    r = 1 + 0.1 * np.cos(2 * t) + 0.08 * np.sin(3 * t)
    D = 0.1 * np.column_stack([r * np.cos(t), r * np.sin(t)]) + 0.01
    C = fsvs.warp_rotation(D, fsvs.so3_exp([0.05, -0.04, 0.2]))
    square = np.array([[100.0, 100.0], [3000.0, 120.0], [2900.0, 3000.0], [120.0, 2900.0]])
    image = fsvs.render_polygons([square], 4096, 4096)
    calls = {
        "estimate_rotation": lambda: fsvs.estimate_rotation(
            C, D, axes="xyz", max_iterations=10000, tolerance_deg=1e-300
        ),
        "render_polygons": lambda: fsvs.render_polygons([square], 4096, 4096, blur_sigma=200.0),
        "contour_outline": lambda: fsvs.contour_outline(image, smooth_sigma=200.0),
    }
    print("start", flush=True)
    t0 = time.perf_counter()
    try:
        calls[which]()
    except KeyboardInterrupt:
        print(f"interrupted {time.perf_counter() - t0:.3f}", flush=True)
    else:
        print(f"finished {time.perf_counter() - t0:.3f}", flush=True)
    """
)


@pytest.mark.parametrize("which", ["estimate_rotation", "render_polygons", "contour_outline"])
def test_a_long_core_call_stops_on_ctrl_c(which: str) -> None:
    import signal
    import time

    # the child gets SIGINT's default action even when this test runs in a background
    # job (the shell ignores SIGINT there, and a child inherits that)
    proc = subprocess.Popen(
        [sys.executable, "-c", _LONG, which],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "start"
        time.sleep(0.3)
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        line = proc.stdout.readline().split()
        stopped = time.perf_counter() - sent
        assert proc.wait(timeout=30) == 0, proc.stderr.read() if proc.stderr else ""
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert line and line[0] == "interrupted", line
    assert stopped < 1.0, stopped
