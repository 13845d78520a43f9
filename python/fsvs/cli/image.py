"""``fsvs velocity`` and ``fsvs track``: control steps from real images and videos.

Both read a camera file (:func:`fsvs.imaging.load_camera`: TOML or OpenCV
YAML/XML), extract the target contour of the desired image and of each current
image (:func:`fsvs.imaging.extract_contour`) and run one control step
(:func:`fsvs.imaging.velocity_from_contours`).  ``docs/images.md`` documents them.

Exit codes: 0 success (``track``: a velocity for every frame), 1 ``track`` ran but
some frames had no usable contour (their CSV rows say why), 2 invalid input: an
unreadable image, video or camera file, or no single whole contour in an input
image (``fsvs: error: <file>: <what was wrong>`` on stderr).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Optional

from ..config.limits import MAX_TARGET_POINTS, MIN_CONTOUR_POINTS

__all__ = ["add_commands"]

#: The columns of the ``fsvs track`` CSV, in order.
TRACK_COLUMNS = (
    "frame",
    "time_s",
    "ok",
    "vx",
    "vy",
    "vz",
    "wx",
    "wy",
    "wz",
    "shift",
    "offset",
    "score",
    "error_rms",
    "message",
)


def _error(message: str) -> int:
    print(f"fsvs: error: {message}", file=sys.stderr)
    return 2


def _add_control_options(parser: argparse.ArgumentParser) -> None:
    from ..imaging.laws import VELOCITY_METHODS

    parser.add_argument(
        "--camera", required=True, metavar="CAM", help="camera file: TOML or OpenCV YAML/XML"
    )
    parser.add_argument("--desired", required=True, metavar="DESIRED", help="desired image")
    parser.add_argument(
        "--method",
        default="correspondence-free",
        metavar="METHOD",
        help=f"control law: {', '.join(VELOCITY_METHODS)} (default: correspondence-free)",
    )
    parser.add_argument(
        "--depth", type=float, default=1.0, metavar="Z", help="desired depth Z* in metres (1.0)"
    )
    parser.add_argument("--gain", type=float, default=0.5, help="gain lambda (default 0.5)")
    parser.add_argument(
        "--n-points", type=int, default=100, metavar="N", help="contour points (default 100)"
    )
    parser.add_argument(
        "--smooth",
        type=float,
        default=0.0,
        metavar="SIGMA",
        help="Gaussian pre-smoothing of the images before extraction, pixels (default 0)",
    )
    parser.add_argument(
        "--polarity",
        choices=("auto", "dark", "bright"),
        default="auto",
        help="dark target on a bright background, or bright on dark (default: auto)",
    )


#: the extraction's parameters (an error's ``parameter``) as options of these commands
EXTRACT_OPTIONS = {"smooth_sigma": "--smooth", "polarity": "--polarity"}


class _InputError(Exception):
    """A bad input file: the message names it (exit code 2)."""


def _check_options(args: argparse.Namespace) -> None:
    from ..imaging.laws import check_velocity_method

    try:
        check_velocity_method(args.method)
    except ValueError as err:
        raise _InputError(f"--method: {err}") from None
    if not (math.isfinite(args.depth) and args.depth > 0.0):
        raise _InputError(f"--depth: expected a positive depth in metres, got {args.depth}")
    if not (math.isfinite(args.gain) and args.gain > 0.0):
        raise _InputError(f"--gain: expected a positive gain, got {args.gain}")
    if not MIN_CONTOUR_POINTS <= args.n_points <= MAX_TARGET_POINTS:
        raise _InputError(
            f"--n-points: expected an integer in [{MIN_CONTOUR_POINTS}, {MAX_TARGET_POINTS}], "
            f"got {args.n_points}"
        )
    if not (math.isfinite(args.smooth) and args.smooth >= 0.0):
        raise _InputError(f"--smooth: expected a non-negative sigma (pixels), got {args.smooth}")


def _camera(path: str) -> Any:
    from ..imaging.camera_file import CameraFileError, load_camera

    try:
        return load_camera(path)
    except CameraFileError as err:
        raise _InputError(str(err)) from None
    except ImportError as err:
        raise _InputError(str(err)) from None


def _contour(image: Any, camera: Any, args: argparse.Namespace, name: str, factor: int = 1) -> Any:
    from .._fsvs import ImageError
    from ..imaging.extract import extract_contour

    try:
        return extract_contour(
            image,
            camera,
            factor * args.n_points,
            smooth_sigma=args.smooth,
            polarity=args.polarity,
        )
    except ImageError as err:
        # an option the core refused (its range, e.g. smooth_sigma <= 1000) is named as
        # the command line's option, anything else as a problem of the image file
        option = EXTRACT_OPTIONS.get(err.parameter or "")
        raise _InputError(f"{option or name}: {err}") from None


def _registration_factor(args: argparse.Namespace) -> int:
    """How many times N samples the current contour gets: the registering laws take a
    denser sampling (docs/images.md), the others N."""
    from ..config.methods import REGISTERING_METHODS
    from ..imaging.laws import IMAGE_REGISTRATION_FACTOR

    return IMAGE_REGISTRATION_FACTOR if args.method in REGISTERING_METHODS else 1


def _law(image: Any, camera: Any, args: argparse.Namespace) -> Any:
    """The law for the desired image (its contour at N points, and the denser model)."""
    from ..imaging.laws import ContourLaw

    desired = _contour(image, camera, args, args.desired)
    factor = _registration_factor(args)
    model = _contour(image, camera, args, args.desired, factor) if factor > 1 else None
    try:
        return ContourLaw(desired, args.method, depth=args.depth, gain=args.gain, model=model)
    except ValueError as err:
        raise _InputError(f"{args.desired}: the control law failed: {err}") from None


def _image(path: str) -> Any:
    from ..imaging.camera_file import ImageReadError, read_image

    try:
        return read_image(path)
    except ImageReadError as err:
        raise _InputError(str(err)) from None
    except ImportError as err:  # reading image files needs OpenCV
        raise _InputError(str(err)) from None


def _cmd_velocity(args: argparse.Namespace) -> int:
    try:
        _check_options(args)
        camera = _camera(args.camera)
        law = _law(_image(args.desired), camera, args)
        factor = _registration_factor(args)
        current = _contour(_image(args.current), camera, args, args.current, factor)
        try:
            step = law.step(current)
        except ValueError as err:
            raise _InputError(f"{args.current}: the control law failed: {err}") from None
    except _InputError as err:
        return _error(str(err))
    out = {
        "current": args.current,
        "desired": args.desired,
        "camera": args.camera,
        **step,
        "depth": args.depth,
        "gain": args.gain,
        "n_points": args.n_points,
    }
    print(json.dumps(out, indent=2))
    return 0


def _progress(total: Optional[int], enabled: bool) -> Any:
    if not enabled:
        return None
    try:
        from tqdm import tqdm  # type: ignore[import-untyped, import-not-found, unused-ignore]
    except ImportError:
        return None
    return tqdm(total=total, unit="frame", desc="track", leave=False)


#: The stages timed by ``fsvs track``, in the order of a frame.
TRACK_STAGES = ("read", "extract", "law")


def _latency_summary(frames: int, wall_s: float, stages: dict[str, list[float]]) -> str:
    """``fps`` over the whole run and the p50/p99 latency (ms) of each stage and a frame."""
    import numpy as np

    totals = np.sum([np.asarray(stages[k]) for k in TRACK_STAGES], axis=0)
    parts = []
    for name, values in [*((k, stages[k]) for k in TRACK_STAGES), ("frame", list(totals))]:
        ms = 1e3 * np.asarray(values, dtype=np.float64)
        parts.append(f"{name} {np.percentile(ms, 50):.3f}/{np.percentile(ms, 99):.3f}")
    fps = frames / wall_s if wall_s > 0.0 else float("inf")
    return f"{fps:.1f} frames/s; latency p50/p99 ms: " + ", ".join(parts)


def _cmd_track(args: argparse.Namespace) -> int:
    from .._fsvs import ImageError
    from ..imaging.camera_file import require_cv2
    from ..imaging.extract import extract_contour

    try:
        _check_options(args)
        try:
            cv2 = require_cv2()
        except ImportError as err:
            raise _InputError(str(err)) from None
        camera = _camera(args.camera)
        law = _law(_image(args.desired), camera, args)
        factor = _registration_factor(args)
        if args.frames is not None and args.frames < 1:
            raise _InputError(f"--frames: expected at least 1, got {args.frames}")
        if Path(args.out).is_dir():
            raise _InputError(f"--out {args.out}: is a directory; give the CSV file to write")
        live = args.video.isdigit()
        if live:  # a camera index: OpenCV's VideoCapture(index)
            capture = cv2.VideoCapture(int(args.video))
            if not capture.isOpened():
                raise _InputError(f"camera {args.video}: cannot open (is a camera connected?)")
        else:
            if Path(args.video).is_dir():
                raise _InputError(f"{args.video}: is a directory, not a video file")
            if not Path(args.video).is_file():
                raise _InputError(f"{args.video}: no such file")
            capture = cv2.VideoCapture(args.video)
            if not capture.isOpened():
                raise _InputError(f"{args.video}: cannot open as a video")
    except _InputError as err:
        return _error(str(err))
    fps = float(capture.get(cv2.CAP_PROP_FPS) or 0.0)
    count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
    size = (int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)), int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT)))
    if size[0] > 0 and size[1] > 0 and size != camera.size:
        capture.release()
        return _error(
            f"{args.video}: the frames are {size[0]}x{size[1]} pixels but the camera "
            f"({args.camera}) is {camera.width}x{camera.height}"
        )
    out = Path(args.out)
    tmp = out.with_name(f".{out.name}.tmp")
    failed = 0
    frames = 0
    stages: dict[str, list[float]] = {k: [] for k in TRACK_STAGES}
    bar = _progress(count if count > 0 else None, not args.quiet and sys.stdout.isatty())
    try:
        with open(tmp, "w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(TRACK_COLUMNS)
            started = time.perf_counter()
            try:
                while args.frames is None or frames < args.frames:
                    t0 = time.perf_counter()
                    ok, frame = capture.read()
                    if not ok:
                        break
                    t1 = time.perf_counter()
                    t2 = t3 = 0.0
                    time_s = frames / fps if fps > 0.0 else float("nan")
                    row: list[Any] = [frames, f"{time_s:.6g}"]
                    try:
                        current = extract_contour(
                            frame,
                            camera,
                            factor * args.n_points,
                            smooth_sigma=args.smooth,
                            polarity=args.polarity,
                        )
                        t2 = time.perf_counter()
                        step = law.step(current)
                        t3 = time.perf_counter()
                    except (ImageError, ValueError) as err:
                        t2 = t2 or time.perf_counter()  # a frame without a contour
                        t3 = time.perf_counter()
                        failed += 1
                        row += [0] + [""] * 10 + [str(err)]
                    else:
                        row += [1] + [f"{v:.9g}" for v in step["velocity"]]
                        row += [step["shift"]]
                        row += ["" if step[k] is None else f"{step[k]:.9g}" for k in _CSV_NUMBERS]
                        row += [""]
                    stages["read"].append(t1 - t0)
                    stages["extract"].append(t2 - t1)
                    stages["law"].append(t3 - t2)
                    writer.writerow(row)
                    frames += 1
                    if bar is not None:
                        bar.update(1)
            except KeyboardInterrupt:  # a live camera stops on Ctrl-C: keep the rows
                pass
        wall_s = time.perf_counter() - started
        if frames == 0:
            os.unlink(tmp)
            return _error(f"{args.video}: no frame could be read")
        os.replace(tmp, out)
    except OSError as err:
        if tmp.exists():
            tmp.unlink()
        return _error(f"{err.filename or args.out}: {err.strerror or err}")
    finally:
        capture.release()
        if bar is not None:
            bar.close()
    if not args.quiet:
        print(f"{frames} frames, {frames - failed} with a velocity -> {out}")
        print(_latency_summary(frames, wall_s, stages))
    return 0 if failed == 0 else 1


def _cmd_render(args: argparse.Namespace) -> int:
    """Write the desired and start images of a scenario (and a video of its run)."""
    from ..config.scenario import (
        builtin_scenario_path,
        builtin_scenarios,
        load_scenario,
    )
    from ..imaging.camera_file import require_cv2
    from ..imaging.sensor import ImageSensor
    from ..sim.simulator import Simulator, simulate

    try:
        cv2 = require_cv2()
    except ImportError as err:
        return _error(str(err))
    source = Path(args.scenario)
    if not source.exists() and args.scenario in builtin_scenarios():
        source = builtin_scenario_path(args.scenario)
    scenario = load_scenario(source)  # a ScenarioError is reported by fsvs.cli.main
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sim = Simulator(scenario)
    sensor = ImageSensor(scenario)
    cam = scenario.camera
    written = []

    def write_png(name: str, image: Any) -> None:
        path = out / name
        if not cv2.imwrite(str(path), image):
            raise OSError(f"cannot write {path}")
        written.append(path)

    write_png("desired.png", sensor.render(sim.cdMo, sim.contour, None))
    write_png("start.png", sensor.render(sim.start_cMo, sim.contour, None))
    camera_file = out / "camera.toml"
    camera_file.write_text(
        f"# the camera of {scenario.name}\n[camera]\nfx = {cam.fx!r}\nfy = {cam.fy!r}\n"
        f"cx = {cam.cx!r}\ncy = {cam.cy!r}\nwidth = {cam.width}\nheight = {cam.height}\n",
        encoding="utf-8",
    )
    written.append(camera_file)
    if args.video:
        result = simulate(scenario)
        video = out / "run.avi"
        fps = 1.0 / (scenario.dt * max(1, args.every))  # the video plays in real time
        writer = cv2.VideoWriter(
            str(video), cv2.VideoWriter_fourcc(*"MJPG"), fps, (cam.width, cam.height), False
        )
        if not writer.isOpened():
            return _error(f"{video}: cannot write a video (OpenCV has no MJPG writer?)")
        try:
            for cMo in result.poses[:: max(1, args.every)]:
                try:
                    writer.write(sensor.render(cMo, sim.contour, None))
                except ValueError:  # the target behind the camera: the run was lost there
                    break
        finally:
            writer.release()
        written.append(video)
        if not args.quiet:
            print(f"{scenario.name}: {result.status} after {result.iterations} iterations")
    if not args.quiet:
        print(f"wrote {', '.join(str(p) for p in written)}")
        print(
            f"try: fsvs velocity {out / 'start.png'} --desired {out / 'desired.png'} "
            f"--camera {camera_file} --method straight-line"
        )
    return 0


#: The optional numbers of a step in the CSV ("" where the law has none).
_CSV_NUMBERS = ("offset", "score", "error_rms")


def add_commands(commands: Any) -> None:
    """Register ``velocity``, ``track`` and ``render`` on the ``fsvs`` sub-command parser."""
    velocity = commands.add_parser(
        "velocity", help="one control step from a desired and a current image (JSON)"
    )
    velocity.add_argument("current", metavar="CURRENT", help="current image")
    _add_control_options(velocity)
    velocity.set_defaults(handler=_cmd_velocity)

    track = commands.add_parser(
        "track", help="a control step for every frame of a video or a live camera (CSV)"
    )
    track.add_argument(
        "video",
        metavar="VIDEO",
        help="video file (anything OpenCV reads), or a camera index such as 0 (live)",
    )
    track.add_argument(
        "--frames", type=int, default=None, metavar="K", help="stop after K frames (live: Ctrl-C)"
    )
    _add_control_options(track)
    track.add_argument("--out", required=True, metavar="FILE", help="CSV file to write")
    track.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    track.set_defaults(handler=_cmd_track)

    render = commands.add_parser(
        "render", help="write a scenario's desired and start images (and a video of its run)"
    )
    render.add_argument(
        "scenario", metavar="SCENARIO", help="scenario TOML file, or a built-in name (fsvs list)"
    )
    render.add_argument("--out", required=True, metavar="DIR", help="output folder")
    render.add_argument(
        "--video", action="store_true", help="also run the scenario and write run.avi"
    )
    render.add_argument(
        "--every", type=int, default=1, metavar="K", help="video: every K-th sample (default 1)"
    )
    render.add_argument("--quiet", action="store_true", help="print nothing on success")
    render.set_defaults(handler=_cmd_render)
