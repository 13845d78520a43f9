"""Campaign runners: every method from every start, in-process, in a process pool
or on a ``dask.distributed`` cluster (the same rows whatever the backend).

A run that raises is recorded with status ``error`` (its message in the row), never
fatal to the campaign.
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import time
from typing import Any, Callable, Optional, Sequence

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


def run_campaign(
    campaign: Campaign,
    workers: Optional[int] = None,
    client: Optional[Any] = None,
    progress: bool = False,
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

    def collect(chunk_result: list[tuple[int, dict[str, Any], float]]) -> None:
        for index, row, seconds in chunk_result:
            outputs[index] = (row, seconds)
        if bar is not None:
            bar.update(len(chunk_result))

    try:
        if client is not None:
            backend, count = "dask", 0
            _run_dask(client, _chunks(jobs, 8), collect)
        else:
            count = int(workers) if workers is not None else (os.cpu_count() or 1)
            count = max(1, min(count, len(jobs)))
            if count == 1:
                backend = "serial"
                for job in jobs:
                    collect([_run_job(job)])
            else:
                backend = "processes"
                with concurrent.futures.ProcessPoolExecutor(max_workers=count) as pool:
                    futures = [pool.submit(_run_chunk, chunk) for chunk in _chunks(jobs, count)]
                    try:
                        for future in concurrent.futures.as_completed(futures):
                            collect(future.result())
                    except BaseException:
                        for future in futures:
                            future.cancel()
                        raise
    finally:
        if bar is not None:
            bar.close()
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
