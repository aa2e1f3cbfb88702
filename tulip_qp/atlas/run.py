"""Running the atlas's jobs on Dask (``dask.distributed``), with the disk cache and a progress bar.

Each job is one call of :func:`run_job`, a pure function of its :class:`~tulip_qp.atlas.grid.AtlasJob`
(the search is deterministic, :mod:`tulip_qp.sweep`), submitted to a Dask cluster: by default a
``LocalCluster`` of worker processes on this machine (nothing to start), or an existing scheduler
(``tcp://host:8786``) whose workers have this package installed. Results come back to this
process, which writes each to the cache (:mod:`tulip_qp.atlas.cache`) as soon as it arrives, so an
interrupted atlas keeps every finished search and the next run submits only the others.

A job that raises, a worker lost, or a search past its time limit is recorded with its error and
does not stop the other jobs.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tqdm import tqdm

from tulip_qp.atlas.cache import load_entry, store_entry
from tulip_qp.atlas.grid import AtlasJob, urdf_sha256
from tulip_qp.sweep import largest_impulse
from tulip_qp.validation import check_integer


def require_dask():
    """The ``distributed`` module; ``ImportError`` with the install command if Dask is missing."""
    try:
        import dask  # noqa: F401
        import distributed
    except ImportError as error:
        raise ImportError("tulip-qp atlas needs Dask: pip install -e '.[atlas]'") from error
    return distributed


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator:
    """A ``distributed.Client``: of an existing scheduler, or of a new local cluster of processes.

    Parameters
    ----------
    scheduler
        Address of a running scheduler (``tcp://host:8786``); None starts a ``LocalCluster``.
    workers
        Worker processes of the local cluster, one thread each (default: the core count).

    Raises
    ------
    ValueError
        If ``workers`` is not a positive integer, or is given with ``scheduler``.
    ImportError
        If Dask is not installed.
    """
    if workers is not None:
        check_integer("", "--workers", workers, 1)
    if workers is not None and scheduler is not None:
        raise ValueError(f"--workers {workers} applies to the local cluster, not to --scheduler {scheduler}")
    distributed = require_dask()
    if scheduler is not None:
        try:
            client = distributed.Client(scheduler, timeout="20s")
        except OSError as error:
            raise ValueError(f"--scheduler {scheduler}: cannot connect ({error})") from error
        with client:
            yield client
        return
    with (
        distributed.LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            # no dashboard; the scheduler's HTTP routes on a free port (its default, 8787, may be taken)
            scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"},
            silence_logs=logging.ERROR,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def run_job(job: AtlasJob, timeout: float | None = None) -> dict:
    """One job on a worker: ``{"status", "result", "error", "compute_s"}``.

    ``result`` is the :class:`~tulip_qp.sweep.SweepResult` as a dict (``status`` ``ok``), or None
    when the search ran past ``timeout`` s (``status`` ``timeout``, checked between pushes). Any
    other exception propagates to the caller, which records it.

    Raises
    ------
    ValueError
        If the worker's URDF file is not the one the job was built for (another version of the
        package, or another file at that path).
    """
    start = time.perf_counter()
    found = urdf_sha256(job.model)
    if found != job.urdf_sha256:
        raise ValueError(
            f"{job.model}: this worker's URDF (sha256 {found[:12]}) is not the one the job was built for "
            f"({job.urdf_sha256[:12]}); install the same tulip_qp on every worker"
        )
    try:
        result, status, error = asdict(largest_impulse(job.sweep_job(), timeout=timeout)), "ok", ""
    except TimeoutError as timed_out:
        result, status, error = None, "timeout", str(timed_out)
    return {"status": status, "result": result, "error": error, "compute_s": round(time.perf_counter() - start, 3)}


@dataclass
class AtlasRun:
    """The outcome of :func:`run_atlas`.

    Attributes
    ----------
    records : list of dict
        One per job, in the jobs' order: ``{"job", "status", "result", "error", "compute_s"}``.
    computed, cached, failed : int
        Jobs run now, jobs read from the cache, and jobs that ended in an error or a timeout.
    wall_s : float
        Wall time of the run (s), cluster start-up excluded.
    """

    records: list[dict] = field(default_factory=list)
    computed: int = 0
    cached: int = 0
    failed: int = 0
    wall_s: float = 0.0


def run_atlas(
    jobs: list[AtlasJob],
    cache_dir: str | Path,
    client,
    timeout: float | None = None,
    show_progress: bool = True,
) -> AtlasRun:
    """Every job's result: from the cache, or computed on ``client``'s cluster and then cached.

    Parameters
    ----------
    jobs
        The grid (:func:`~tulip_qp.atlas.grid.build_grid`); a job given twice is run once.
    cache_dir
        Folder of the cache entries (created if missing).
    client
        A ``distributed.Client`` (:func:`dask_client`).
    timeout
        Time limit of each search (s), checked between its pushes; None for none.
    show_progress
        Show a tqdm bar over the jobs.

    Raises
    ------
    ValueError
        If ``timeout`` is not a number > 0.
    """
    if timeout is not None and not timeout > 0.0:
        raise ValueError(f"--timeout must be > 0 s, got {timeout}")
    distributed = require_dask()
    start = time.perf_counter()
    run = AtlasRun()
    outcomes: dict[AtlasJob, dict] = {}
    for job in jobs:
        entry = None if job in outcomes else load_entry(cache_dir, job)
        if entry is not None:
            outcomes[job] = {"status": "ok", "result": entry["result"], "error": "", "compute_s": entry["compute_s"]}
            run.cached += 1
    # the QP's searches take a few times the VMC's: submitted first (Dask runs them in that order), so that
    # the short ones fill the end
    pending = sorted(dict.fromkeys(job for job in jobs if job not in outcomes), key=lambda job: job.gains != "")
    futures = {client.submit(run_job, job, timeout, pure=False): job for job in pending}
    with tqdm(total=len(pending), desc="atlas", unit="job", disable=not show_progress) as bar:
        for future in distributed.as_completed(futures):
            job = futures[future]
            try:
                outcome = future.result()
            except Exception as error:  # the job's own exception or a lost worker: recorded, not fatal
                outcome = {"status": "error", "result": None, "error": f"{type(error).__name__}: {error}"}
                outcome["compute_s"] = None
            if outcome["status"] == "ok":
                store_entry(cache_dir, job, outcome["result"], outcome["compute_s"])
            outcomes[job] = outcome
            run.computed += 1
            bar.update(1)
    run.records = [{"job": job, **outcomes[job]} for job in jobs]
    run.failed = sum(record["status"] != "ok" for record in run.records)
    run.wall_s = time.perf_counter() - start
    return run
