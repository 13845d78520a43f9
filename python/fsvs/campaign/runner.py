"""Campaign runners: every method from every start, in-process, in a process pool
or on a ``dask.distributed`` cluster (the same rows whatever the backend).

A run that raises is recorded with status ``error`` (its message in the row), never
fatal to the campaign.
"""

from __future__ import annotations

import concurrent.futures
import json
import math
import os
import signal
import time
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, Union

from ..config.campaign import Campaign
from ..config.scenario import scenario_from_dict
from ..config.schema import ScenarioError
from ..sim.progress import progress_bar
from ..sim.result import Status
from .results import TRIAL_COLUMNS, CampaignResult
from .sampling import Start, sample_starts, trial_scenario_dict

# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------

#: One run: (row index, trial row prefix, run source, scenario mapping).
_Job = tuple[int, dict[str, Any], str, dict[str, Any]]


def _run_job(job: _Job) -> tuple[int, dict[str, Any], float]:
    """Run one (trial, method); never raises for a run's own failure (status ``error``)."""
    from ..sim.simulator import simulate

    index, prefix, source, data = job
    row = dict(prefix)
    started = time.perf_counter()
    try:
        result = simulate(scenario_from_dict(data, source=source))
    except ScenarioError as err:
        row.update(_error_fields(str(err)))
    except Exception as err:  # a bug in a method must not end a long campaign
        row.update(_error_fields(f"{type(err).__name__}: {err}"))
    else:
        row.update(
            status=result.status,
            iterations=int(result.iterations),
            final_translation_error_m=float(result.final_translation_error_m),
            final_rotation_error_deg=float(result.final_rotation_error_deg),
            final_feature_rms=float(result.final_feature_rms),
            max_line_deviation_m=float(result.max_line_deviation_m),
            path_length_m=float(result.path_length_m),
            message=result.stop_reason,
        )
    return index, row, time.perf_counter() - started


def _error_fields(message: str) -> dict[str, Any]:
    return {
        "status": Status.ERROR,
        "iterations": 0,
        "final_translation_error_m": math.nan,
        "final_rotation_error_deg": math.nan,
        "final_feature_rms": math.nan,
        "max_line_deviation_m": math.nan,
        "path_length_m": math.nan,
        "message": message,
    }


def _run_chunk(jobs: list[_Job]) -> list[tuple[int, dict[str, Any], float]]:
    return [_run_job(job) for job in jobs]


def _jobs(campaign: Campaign, starts: Sequence[Start]) -> list[_Job]:
    jobs: list[_Job] = []
    for start in starts:
        for method in campaign.methods:
            prefix = {
                "trial": start.trial,
                "method": method,
                "tilt_deg": start.tilt_deg,
                "azimuth_deg": start.azimuth_deg,
                "inplane_deg": start.inplane_deg,
                "distance_m": start.distance_m,
                "offset_m": start.offset_m,
                "shape": start.shape,
                "target_seed": start.target_seed,
                "pixel_sigma": start.pixel_sigma,
                "seed": start.seed,
            }
            source = f"{campaign.source} (trial {start.trial}, {method})"
            data = trial_scenario_dict(campaign, start, method)
            jobs.append((len(jobs), prefix, source, data))
    return jobs


def _chunks(jobs: list[_Job], workers: int) -> list[list[_Job]]:
    size = max(1, min(16, len(jobs) // (4 * max(workers, 1))))
    return [jobs[i : i + size] for i in range(0, len(jobs), size)]


#: The journal of finished runs a campaign keeps in its output folder while it runs
#: (``run_campaign(journal=...)``): one JSON line per run, removed once the tables are
#: written; an interrupted campaign continues from it with ``resume=True``.
JOURNAL_NAME = "trials.partial.jsonl"


def _journal_key(campaign: Campaign) -> dict[str, Any]:
    """What a journal must match to be resumed: the same campaign, trials and seed."""
    return {
        "campaign": campaign.name,
        "trials": campaign.trials,
        "seed": campaign.seed,
        "methods": list(campaign.methods),
    }


def _read_journal(path: Path, campaign: Campaign) -> dict[int, tuple[dict[str, Any], float]]:
    """The finished runs of an earlier, interrupted run of ``campaign`` (by job index)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    try:
        header = json.loads(lines[0]) if lines else None
    except ValueError:
        header = None
    if header != _journal_key(campaign):
        raise ScenarioError(
            path,
            None,
            f"the partial results are not those of this campaign ({_journal_key(campaign)}); "
            "run without --resume to start again",
        )
    done: dict[int, tuple[dict[str, Any], float]] = {}
    for line in lines[1:]:
        try:
            entry = json.loads(line)
            done[int(entry["index"])] = (dict(entry["row"]), float(entry["seconds"]))
        except (ValueError, KeyError, TypeError):
            break  # the last line of a run killed while writing it: run it again
    return done


def run_campaign(
    campaign: Campaign,
    workers: Optional[int] = None,
    client: Optional[Any] = None,
    progress: bool = False,
    journal: Optional[Union[str, Path]] = None,
    resume: bool = False,
) -> CampaignResult:
    """Run every method from every start of ``campaign``.

    Backends: ``client`` (a ``dask.distributed.Client``): ``client.map`` over
    chunks of runs and ``client.gather``; otherwise ``workers`` processes
    (:class:`concurrent.futures.ProcessPoolExecutor`, default ``os.cpu_count()``);
    ``workers = 1`` runs in this process.  The rows are the same on every backend
    (each run depends only on its trial's start and seed) and come back in trial
    then method order.  A run that raises (a :class:`ScenarioError`, e.g. a method
    that cannot handle the drawn shape, or any other exception) is recorded with
    status ``error`` and the message.  ``progress`` shows a tqdm bar over the runs
    if tqdm is installed.

    ``journal``: a file to which every finished run is appended (one JSON line, exact
    floats) as it finishes, so that an interrupted campaign (Ctrl-C raises
    ``KeyboardInterrupt`` out of this call; the worker processes ignore SIGINT and
    finish their current chunk) keeps its runs.  With ``resume`` the runs already in
    the journal are taken from it instead of being run again: the result is the one
    of an uninterrupted campaign (each run depends only on its trial).  The caller
    removes the journal once it has written the result.
    """
    if client is not None and workers is not None:
        raise ValueError("give either workers (process pool) or client (dask), not both")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    started = time.perf_counter()
    starts = sample_starts(campaign)
    jobs = _jobs(campaign, starts)
    bar = progress_bar(len(jobs), campaign.name, unit="run", leave=True) if progress else None
    outputs: list[Optional[tuple[dict[str, Any], float]]] = [None] * len(jobs)
    journal_file = None
    if journal is not None:
        path = Path(journal)
        if resume and path.exists():
            for index, finished in _read_journal(path, campaign).items():
                if 0 <= index < len(jobs):
                    outputs[index] = finished
        journal_file = open(path, "w", encoding="utf-8")  # noqa: SIM115 - closed below
        journal_file.write(json.dumps(_journal_key(campaign)) + "\n")
        for index, finished_run in enumerate(outputs):
            if finished_run is not None:
                journal_file.write(_journal_line(index, *finished_run))
        journal_file.flush()
    jobs = [job for job in jobs if outputs[job[0]] is None]
    if bar is not None:
        bar.update(len(outputs) - len(jobs))

    def collect(chunk_result: list[tuple[int, dict[str, Any], float]]) -> None:
        for index, row, seconds in chunk_result:
            outputs[index] = (row, seconds)
            if journal_file is not None:
                journal_file.write(_journal_line(index, row, seconds))
        if journal_file is not None:
            journal_file.flush()
        if bar is not None:
            bar.update(len(chunk_result))

    try:
        if client is not None:
            backend, count = "dask", 0
            _run_dask(client, _chunks(jobs, 8), collect)
        else:
            count = int(workers) if workers is not None else (os.cpu_count() or 1)
            count = max(1, min(count, len(jobs) or 1))
            if count == 1:
                backend = "serial"
                for job in jobs:
                    collect([_run_job(job)])
            else:
                backend = "processes"
                with concurrent.futures.ProcessPoolExecutor(
                    max_workers=count, initializer=_ignore_sigint
                ) as pool:
                    futures = [pool.submit(_run_chunk, chunk) for chunk in _chunks(jobs, count)]
                    collected: set[concurrent.futures.Future[Any]] = set()
                    try:
                        for future in concurrent.futures.as_completed(futures):
                            collect(future.result())
                            collected.add(future)
                    except BaseException:
                        for future in futures:
                            future.cancel()
                        # the chunks already running finish: keep them in the journal
                        # (once each; a second Ctrl-C stops waiting for them)
                        for future in futures:
                            if not future.cancelled() and future not in collected:
                                try:
                                    collect(future.result())
                                except Exception:  # noqa: BLE001 - the first error wins
                                    pass
                        raise
    finally:
        if bar is not None:
            bar.close()
        if journal_file is not None:
            journal_file.close()
    rows: list[dict[str, Any]] = []
    seconds: list[float] = []
    for output in outputs:
        assert output is not None
        rows.append({c: output[0].get(c) for c in TRIAL_COLUMNS})
        seconds.append(output[1])
    return CampaignResult(
        campaign=campaign,
        starts=starts,
        trials=rows,
        run_seconds=seconds,
        elapsed_s=time.perf_counter() - started,
        backend=backend,
        workers=count,
    )


def _journal_line(index: int, row: dict[str, Any], seconds: float) -> str:
    return json.dumps({"index": index, "row": row, "seconds": seconds}) + "\n"


def _ignore_sigint() -> None:
    """Worker processes leave Ctrl-C to the parent (no traceback per worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_dask(
    client: Any,
    chunks: list[list[_Job]],
    collect: Callable[[list[tuple[int, dict[str, Any], float]]], None],
) -> None:
    futures = client.map(_run_chunk, chunks, pure=False)
    try:
        from distributed import as_completed
    except ImportError:  # pragma: no cover - a client without distributed installed
        for result in client.gather(futures):
            collect(result)
        return
    for future in as_completed(futures):  # type: ignore[no-untyped-call, unused-ignore]
        collect(future.result())
