"""The ``fsvs`` command line: run scenario files, the demo, and the paper's experiments.

Exit codes: 0 converged (every run, for ``reproduce``), 1 ran but did not
converge, 2 invalid input (``fsvs: error: <file>: <key>: <what was expected>``
on stderr, no traceback).  ``campaign`` exits 0 when it ran, whatever the
runs' outcomes (see ``docs/campaign.md``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Optional, Sequence, TextIO

from .._fsvs import __version__
from ..campaign.runner import JOURNAL_NAME
from ..config.model import Scenario
from ..config.scenario import (
    builtin_on_arm,
    builtin_scenario_path,
    builtin_scenarios,
    load_scenario,
    scenario_from_dict,
    with_method,
)
from ..config.schema import ScenarioError, read_scenario_dict
from ..robot.model import robot_extra_installed
from ..sim.result import SimulationResult
from ..sim.simulator import simulate

__all__ = ["main", "summary_lines"]

DEMO_SCENARIO = "paper-fig5-correspondence-free"

#: Comparison figures of ``reproduce``: (file, title, [(scenario, method or None, label)]).
_COMPARISONS: tuple[tuple[str, tuple[tuple[str, Optional[str], str], ...]], ...] = (
    (
        "compare-fig2-fig3.png",
        (
            ("paper-fig2-straight-line-5dof", None, "straight-line (Fig. 2)"),
            ("paper-fig3-ibvs-5dof", None, "IBVS (Fig. 3)"),
        ),
    ),
    (
        "compare-fig4.png",
        (
            ("paper-fig4-path-following", "ibvs", "IBVS (Fig. 4a)"),
            ("paper-fig4-path-following", None, "path following (Fig. 4c)"),
        ),
    ),
    (
        "compare-fig5.png",
        (
            ("paper-fig5-correspondence-free", "ibvs", "IBVS, true correspondence"),
            ("paper-fig5-correspondence-free", None, "correspondence-free (Fig. 5)"),
        ),
    ),
    (  # on an arm (docs/robot.md): IBVS stops at a joint limit
        "compare-robot.png",
        (
            ("robot-panda-fig5-inplane135", "ibvs", "IBVS on the Panda (true correspondence)"),
            ("robot-panda-fig5-inplane135", None, "straight-line on the Panda"),
        ),
    ),
)


def _error(message: str) -> int:
    print(f"fsvs: error: {message}", file=sys.stderr)
    return 2


def summary_lines(result: SimulationResult) -> list[str]:
    """A short human-readable summary of a result (status, errors, path, shift)."""
    lines = [
        f"{result.name} ({result.method}): {result.status} after {result.iterations} iterations"
        + (
            f" ({result.stop_reason})"
            if result.status in ("target_lost", "diverged", "joint_limit")
            else ""
        ),
        f"  final feature RMS    {result.final_feature_rms:.3g} (normalized)",
        f"  final pose error     {result.final_translation_error_m:.3g} m, "
        f"{result.final_rotation_error_deg:.3g} deg",
        f"  path length          {result.path_length_m:.4f} m "
        f"(max deviation from the straight line {result.max_line_deviation_m:.4f} m)",
    ]
    if result.shift is not None:
        s = result.shift
        lines.append(
            f"  shift                true {s['true']}, first {s['first']}, final {s['final']}"
        )
    if result.waypoints is not None:
        w = result.waypoints
        lines.append(
            f"  waypoints            {w['reached']}/{w['total']} reached, "
            f"max deviation from the path {float(w['max_path_deviation_m']):.4f} m"
        )
    if result.robot is not None:
        r = result.robot
        lines.append(
            f"  arm                  {r['model']}: smallest limit margin "
            f"{r['min_limit_margin_deg']:.1f} deg ({r['min_limit_margin_joint']}), joint path "
            f"{r['joint_path_length_rad']:.3f} rad, smallest manipulability "
            f"{r['min_manipulability']:.3g}"
        )
    lines.append(f"  median law time      {result.median_iteration_us:.1f} us per iteration")
    return lines


def _print_summary(result: SimulationResult, stream: TextIO) -> None:
    for line in summary_lines(result):
        print(line, file=stream)


def _progress_wanted(quiet: bool) -> bool:
    return not quiet and sys.stdout.isatty()


def _run_one(
    scenario: Scenario, out: Path, plots: bool, quiet: bool
) -> tuple[SimulationResult, list[Path]]:
    result = simulate(scenario, progress=_progress_wanted(quiet))
    json_path, npz_path = result.save(out)
    written = [json_path, npz_path]
    if plots:
        from ..viz.paths import plot_path_following
        from ..viz.plots import save_figures

        written.extend(save_figures(result, out))
        if scenario.method == "path-following":
            # Fig. 4 (a): IBVS with the true correspondence from the same start.
            ibvs = simulate(with_method(scenario, "ibvs"))
            written.append(plot_path_following(result, ibvs, out / "path_following.png"))
    return result, written


def _cmd_run(args: argparse.Namespace) -> int:
    # a file if one is there, else a built-in scenario of that name (as `fsvs campaign`)
    source = Path(args.file)
    if not source.exists() and args.file in builtin_scenarios():
        source = builtin_scenario_path(args.file)
    scenario = load_scenario(source)
    out = Path(args.out) if args.out else Path("out") / scenario.name
    result, written = _run_one(scenario, out, plots=not args.no_plots, quiet=args.quiet)
    if not args.quiet:
        _print_summary(result, sys.stdout)
        print(f"  wrote {out}/ ({', '.join(p.name for p in written)})")
    return 0 if result.converged else 1


def _cmd_demo(args: argparse.Namespace) -> int:
    scenario = load_scenario(builtin_scenario_path(DEMO_SCENARIO))
    out = Path(args.out)
    started = time.perf_counter()
    result, written = _run_one(scenario, out, plots=True, quiet=False)
    _print_summary(result, sys.stdout)
    print(f"  took {time.perf_counter() - started:.1f} s")
    print(f"results: {out / 'result.json'}, {out / 'trajectory.npz'}")
    print(f"figures: {out / 'summary.png'} (and {', '.join(p.name for p in written[3:])})")
    return 0 if result.converged else 1


def _report_row(result: SimulationResult, folder: str) -> str:
    shift = "–"
    if result.shift is not None:
        shift = f"{result.shift['true']} / {result.shift['first']} / {result.shift['final']}"
    waypoints = "–"
    if result.waypoints is not None:
        w = result.waypoints
        waypoints = f"{w['reached']}/{w['total']}, {float(w['max_path_deviation_m']):.4f} m"
    cells = [
        f"[{result.name}]({folder}/summary.png)",
        result.method,
        result.status,
        str(result.iterations),
        f"{result.final_translation_error_m:.2e}",
        f"{result.final_rotation_error_deg:.2e}",
        f"{result.path_length_m:.4f}",
        f"{result.max_line_deviation_m:.4f}",
        shift,
        waypoints,
        f"{result.median_iteration_us:.1f}",
    ]
    return "| " + " | ".join(cells) + " |"


#: The paper's Figs. 2 and 4 without correspondences (``fsvs reproduce``): each run with
#: the simulator's true correspondence, then as a camera user runs it: the contour
#: listed from another start (a sample offset the law must find) and from images.
CORRESPONDENCE_FREE_RUNS = ("paper-fig2-straight-line-5dof", "paper-fig4-path-following")
_CF_VARIANTS: tuple[tuple[str, str, dict[str, object]], ...] = (
    ("true", "true correspondence (the simulator's)", {"correspondence": "true"}),
    ("offset", "estimated, sample offset 37", {"target.sample_offset": 37}),
    ("image", "estimated, from images (640x480)", {"features": "image"}),
)


def _variant_scenario(name: str, suffix: str, changes: dict[str, object]) -> Scenario:
    data = read_scenario_dict(builtin_scenario_path(name))
    for key, value in changes.items():
        table, _, sub_key = key.partition(".")
        if sub_key:
            data[table] = dict(data.get(table, {}), **{sub_key: value})
        else:
            data[key] = value
    data["name"] = f"{name}--{suffix}"
    return scenario_from_dict(data, source=str(builtin_scenario_path(name)))


def _correspondence_free_section(
    out: Path, quiet: bool
) -> tuple[list[str], list[SimulationResult]]:
    """Run :data:`CORRESPONDENCE_FREE_RUNS` in every variant; the REPORT.md lines and the
    estimated runs (which must converge)."""
    from ..viz.plots import save_figures

    lines = [
        "",
        "## Without correspondences (Figs. 2 and 4)",
        "",
        "The straight-line servo and path following with the simulator's true",
        "correspondence and pose, then as a camera user runs them: the contour listed",
        "from another start (the law finds the correspondence by the contour",
        "registration and path following takes its pose from it), and from rendered",
        "images (the law gets only the extracted contour; docs/images.md).",
        "",
        "| scenario | correspondence | status | iterations | final translation error (m) | "
        "final rotation error (deg) | max line deviation (m) | waypoints reached, max path "
        "deviation |",
        "|" + "---|" * 8,
    ]
    estimated: list[SimulationResult] = []
    for name in CORRESPONDENCE_FREE_RUNS:
        for suffix, label, changes in _CF_VARIANTS:
            scenario = _variant_scenario(name, suffix, changes)
            started = time.perf_counter()
            result = simulate(scenario)
            folder = out / scenario.name
            result.save(folder)
            save_figures(result, folder)
            if suffix != "true":
                estimated.append(result)
            waypoints = "–"
            if result.waypoints is not None:
                w = result.waypoints
                waypoints = f"{w['reached']}/{w['total']}, {float(w['max_path_deviation_m']):.4f} m"
            lines.append(
                f"| [{name}]({scenario.name}/summary.png) | {label} | {result.status} | "
                f"{result.iterations} | {result.final_translation_error_m:.2e} | "
                f"{result.final_rotation_error_deg:.2e} | {result.max_line_deviation_m:.4f} | "
                f"{waypoints} |"
            )
            if not quiet:
                print(
                    f"{scenario.name}: {result.status} after {result.iterations} iterations "
                    f"({time.perf_counter() - started:.1f} s) -> {folder}/"
                )
    return lines, estimated


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ..viz.paths import compare_paths, plot_path_following
    from ..viz.plots import save_figures

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[tuple[str, Optional[str]], SimulationResult] = {}
    folders: dict[tuple[str, Optional[str]], str] = {}
    names = [n for n in builtin_scenarios() if robot_extra_installed() or not builtin_on_arm(n)]
    skipped = [n for n in builtin_scenarios() if n not in names]
    comparisons = [c for c in _COMPARISONS if not any(m[0] in skipped for m in c[1])]
    jobs: list[tuple[str, Optional[str]]] = [(name, None) for name in names]
    for _, members in comparisons:
        for name, method, _ in members:
            if (name, method) not in jobs:
                jobs.append((name, method))
    # Fig. 4 of every path-following run needs IBVS from the same start.
    following = [
        name
        for name in names
        if load_scenario(builtin_scenario_path(name)).method == "path-following"
    ]
    jobs.extend((name, "ibvs") for name in following if (name, "ibvs") not in jobs)
    progress = _progress_wanted(args.quiet)
    for name, method in jobs:
        scenario = load_scenario(builtin_scenario_path(name))
        if method is not None:
            scenario = with_method(scenario, method)
        folder = scenario.name
        started = time.perf_counter()
        result = simulate(scenario, progress=progress)
        result.save(out / folder)
        save_figures(result, out / folder)
        results[(name, method)] = result
        folders[(name, method)] = folder
        if not args.quiet:
            print(
                f"{scenario.name}: {result.status} after {result.iterations} iterations "
                f"({time.perf_counter() - started:.1f} s) -> {out / folder}/"
            )
    figures = []
    for filename, members in comparisons:
        runs = [results[(name, method)] for name, method, _ in members]
        labels = [label for _, _, label in members]
        figures.append(compare_paths(runs, labels, out / filename))
    fig4 = [
        plot_path_following(
            results[(name, None)],
            results[(name, "ibvs")],
            out / folders[(name, None)] / "path_following.png",
        )
        for name in following
    ]
    # Straight Cartesian paths (paper Figs. 1-3): fsvs.viz.paper_figures.
    from ..viz.paper_figures import (
        FIG2_SCENARIO,
        FIG3_SCENARIO,
        fig1_figures,
        fig2_fig3_figures,
    )

    straight_figures = fig1_figures(out)
    if (FIG2_SCENARIO, None) in results and (FIG3_SCENARIO, None) in results:
        straight_figures += fig2_fig3_figures(
            out, results[(FIG2_SCENARIO, None)], results[(FIG3_SCENARIO, None)], paths=False
        )
    header = (
        "| run | method | status | iterations | final translation error (m) | "
        "final rotation error (deg) | path length (m) | max line deviation (m) | "
        "shift true / first / final | waypoints reached, max path deviation | "
        "median law time (µs) |"
    )
    lines = [
        "# fsvs: the paper's experiments, reproduced",
        "",
        "Every built-in scenario (`fsvs list`) run by `fsvs reproduce`, plus the IBVS runs",
        "on the same starts that the comparison figures need (`<scenario>--ibvs`).",
        "Poses are errors of the final camera pose in the desired camera frame; path",
        "metrics use the camera centre in the desired camera frame.",
        "",
        header,
        "|" + "---|" * 11,
    ]
    for key, result in results.items():
        lines.append(_report_row(result, folders[key]))
    if skipped:
        lines += ["", f"Not run (they need `pip install 'fsvs[robot]'`): {', '.join(skipped)}."]
        if not args.quiet:
            print(f"skipped (no robot extra: pip install 'fsvs[robot]'): {', '.join(skipped)}")
    lines += ["", "## Comparison figures", ""]
    for (filename, members), path in zip(comparisons, figures):
        title = " vs ".join(label for _, _, label in members)
        lines.append(f"- [{filename}]({path.name}): {title}")
    if fig4:
        lines += ["", "## Path following (paper Fig. 4)", ""]
    for name, path in zip(following, fig4):
        folder = folders[(name, None)]
        lines.append(
            f"- [{folder}/{path.name}]({folder}/{path.name}): (a) IBVS from the same start, "
            f"(b) the specified path, (c) the followed path; the weights over time: "
            f"[{folder}/weights.png]({folder}/weights.png)"
        )
    lines += ["", "## Straight Cartesian paths (paper Figs. 1-3, docs/straight-line.md)", ""]
    lines += [f"- [{path.name}]({path.name})" for path in straight_figures]
    section, estimated = _correspondence_free_section(out, args.quiet)
    lines += section
    (out / "REPORT.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    if not args.quiet:
        print(f"report: {out / 'REPORT.md'}")
        print(f"comparisons: {', '.join(str(p) for p in figures + fig4)}")
        print(f"straight-line figures: {', '.join(str(p) for p in straight_figures)}")
    # The paper's methods must converge; IBVS runs are the baselines they are compared
    # with (5-DOF IBVS of Fig. 3 levels off at 3e-6, above its tolerance: that curved,
    # stalling path is the figure's point), so they are reported, not required. A run
    # with pixel noise (paper-fig5-noise) ends at max_iterations by design (the feature
    # RMS stays at the noise level): it is reported with its final pose error.
    paper_runs = []
    for name in names:
        scenario = load_scenario(builtin_scenario_path(name))
        if scenario.method != "ibvs" and scenario.pixel_sigma == 0.0:
            paper_runs.append(results[(name, None)])
    return 0 if all(r.converged for r in paper_runs + estimated) else 1


def _cmd_campaign(args: argparse.Namespace) -> int:
    from ..campaign.runner import run_campaign
    from ..config.campaign import load_campaign

    campaign = load_campaign(args.file)
    if args.trials is not None:
        campaign = campaign.with_trials(args.trials)
    if args.dask is not None and args.workers is not None:
        return _error("give either --workers (process pool) or --dask ADDRESS, not both")
    client = None
    if args.dask is not None:
        try:
            from distributed import Client
        except ImportError:
            return _error(
                "--dask: needs dask.distributed; install dask[distributed] "
                "(pip install 'dask[distributed]' or 'fsvs[dask]')"
            )
        try:
            client = Client(args.dask, timeout=args.dask_timeout)  # type: ignore[no-untyped-call, unused-ignore]
        except (OSError, TimeoutError, ValueError) as err:
            return _error(f"--dask {args.dask}: cannot connect to the scheduler: {err}")
    out = Path(args.out) if args.out else Path("out") / campaign.name
    out.mkdir(parents=True, exist_ok=True)
    journal = out / JOURNAL_NAME
    try:
        result = run_campaign(
            campaign,
            workers=args.workers,
            client=client,
            progress=_progress_wanted(args.quiet),
            journal=journal,
            resume=args.resume,
        )
    except KeyboardInterrupt:
        kept = max(0, len(journal.read_text(encoding="utf-8").splitlines()) - 1)
        print(
            f"fsvs: interrupted; {kept} finished runs kept in {journal}: continue with "
            f"fsvs campaign {args.file} --out {out} --resume (and the same --trials)",
            file=sys.stderr,
        )
        return 130
    finally:
        if client is not None:
            client.close()  # type: ignore[no-untyped-call, unused-ignore]
    written = result.write(out, plots=not args.no_plots)
    journal.unlink()
    if not args.quiet:
        runs = len(result.trials)
        where = (
            f"dask {args.dask}"
            if result.backend == "dask"
            else f"{result.workers} worker{'s' if result.workers != 1 else ''}"
        )
        print(
            f"{campaign.name}: {campaign.trials} trials x {len(campaign.methods)} methods = "
            f"{runs} runs in {result.elapsed_s:.1f} s ({where})"
        )
        for row in result.summary():
            seconds = [
                s for s, r in zip(result.run_seconds, result.trials) if r["method"] == row["method"]
            ]
            median = row["median_iterations"]
            median_it = f"{median:6.0f}" if median == median else "     –"  # NaN: none converged
            print(
                f"  {row['method']:22s} success {100.0 * row['success_rate']:5.1f} %  "
                f"median iterations {median_it}  "
                f"target lost {100.0 * row['target_lost_rate']:5.1f} %  "
                f"joint limit {100.0 * row['joint_limit_rate']:5.1f} %  "
                f"error {100.0 * row['error_rate']:5.1f} %  "
                f"{sum(seconds) / max(len(seconds), 1):.3f} s per run"
            )
        print(f"  wrote {out}/ ({', '.join(p.name for p in written)})")
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got '{text}'") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got '{text}'") from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return value


def _cmd_list(args: argparse.Namespace) -> int:
    from ..config.campaign import builtin_campaigns

    for name in builtin_scenarios():
        scenario = load_scenario(builtin_scenario_path(name))
        print(f"{name:40s} {scenario.method}")
    for name in builtin_campaigns():
        print(f"{name:40s} campaign (fsvs campaign {name})")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from ..config.campaign import builtin_campaign_path, builtin_campaigns

    if args.name.removesuffix(".toml") in builtin_campaigns():
        path = builtin_campaign_path(args.name.removesuffix(".toml"))
    else:
        path = builtin_scenario_path(args.name)
    sys.stdout.write(path.read_text(encoding="utf-8"))
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fsvs",
        description="Frequency-domain visual servoing on planar contours: simulated runs.",
    )
    parser.add_argument("--version", action="version", version=f"fsvs {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True

    run = commands.add_parser("run", help="run a scenario file or a built-in scenario")
    run.add_argument(
        "file", metavar="FILE", help="scenario TOML file, or a built-in name (fsvs list)"
    )
    run.add_argument("--out", metavar="DIR", help="output folder (default: out/<scenario name>)")
    run.add_argument("--no-plots", action="store_true", help="do not write the PNG figures")
    run.add_argument("--quiet", action="store_true", help="print nothing on success")
    run.set_defaults(handler=_cmd_run)

    demo = commands.add_parser("demo", help=f"run the built-in {DEMO_SCENARIO} scenario")
    demo.add_argument("--out", metavar="DIR", default="fsvs-demo", help="default: fsvs-demo")
    demo.set_defaults(handler=_cmd_demo)

    reproduce = commands.add_parser(
        "reproduce", help="run every built-in paper experiment, comparisons and REPORT.md"
    )
    reproduce.add_argument(
        "--out", metavar="DIR", default="fsvs-reproduce", help="default: fsvs-reproduce"
    )
    reproduce.add_argument("--quiet", action="store_true", help="print nothing on success")
    reproduce.set_defaults(handler=_cmd_reproduce)

    campaign = commands.add_parser(
        "campaign",
        help="run a convergence campaign (many random starts, several methods)",
        description="Run every method of a campaign file from the same random starts and "
        "write trials.csv, summary.csv, summary.md and the success-rate plots "
        "(docs/campaign.md). Exit 0 when it ran, 2 on invalid input.",
    )
    campaign.add_argument(
        "file", metavar="FILE", help="campaign TOML file, or a built-in campaign name"
    )
    campaign.add_argument("--out", metavar="DIR", help="output folder (default: out/<name>)")
    campaign.add_argument(
        "--trials", metavar="N", type=_positive_int, help="number of trials (default: the file's)"
    )
    campaign.add_argument(
        "--workers",
        metavar="N",
        type=_positive_int,
        help="worker processes (default: the number of cores; 1 runs in this process)",
    )
    campaign.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on a dask.distributed scheduler (e.g. tcp://host:8786)",
    )
    campaign.add_argument(
        "--dask-timeout",
        metavar="S",
        type=_positive_float,
        default=30.0,
        help="seconds to wait for the dask scheduler (default: 30)",
    )
    campaign.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    campaign.add_argument(
        "--resume",
        action="store_true",
        help=f"continue an interrupted campaign from the runs kept in DIR/{JOURNAL_NAME} "
        "(same file, --trials and --out)",
    )
    campaign.add_argument("--quiet", action="store_true", help="print nothing on success")
    campaign.set_defaults(handler=_cmd_campaign)

    listing = commands.add_parser("list", help="list the built-in scenarios")
    listing.set_defaults(handler=_cmd_list)

    show = commands.add_parser("show", help="print a built-in scenario file")
    show.add_argument("name", metavar="NAME", help="built-in scenario name (see 'fsvs list')")
    show.set_defaults(handler=_cmd_show)

    # velocity and track: control steps from real images and videos (fsvs.cli.image)
    from .image import add_commands

    add_commands(commands)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``fsvs`` console script; returns the exit code."""
    parser = _parser()
    try:
        args = parser.parse_args(list(argv) if argv is not None else None)
    except SystemExit as stop:  # argparse: --help (0) or a usage error (2)
        return int(stop.code) if isinstance(stop.code, int) else 2
    try:
        code: int = args.handler(args)
        sys.stdout.flush()  # a closed pipe shows up here, not at the interpreter's exit
    except BrokenPipeError:
        # the reader went away (`fsvs list | head -1`): not an error of ours; point
        # stdout at /dev/null so that the interpreter's final flush stays quiet
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except ScenarioError as err:
        return _error(str(err))
    except OSError as err:
        where = err.filename if err.filename else "output"
        return _error(f"{where}: {err.strerror or err}")
    except KeyboardInterrupt:  # Ctrl-C: one line and the shell's code for SIGINT
        print("fsvs: interrupted", file=sys.stderr)
        return 130
    return code
