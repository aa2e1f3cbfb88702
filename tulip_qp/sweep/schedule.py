"""Many jobs' searches, their pushes scheduled over parallel processes."""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

from tqdm import tqdm

from tulip_qp.limit_cache import stored_bracket
from tulip_qp.sweep.evaluate import Evaluator
from tulip_qp.sweep.job import SweepJob
from tulip_qp.sweep.result import SweepResult
from tulip_qp.sweep.search import Search, begin, family
from tulip_qp.validation import check_integer

_EVALUATORS: dict[tuple[SweepJob, bool], Evaluator] = {}


def _run_push(job: SweepJob, impulse: float, full_length: bool = False) -> tuple[bool, str, dict]:
    """Worker-process task; each process builds a job's robot, controller and posture once."""
    key = (job, full_length)
    if key not in _EVALUATORS:
        _EVALUATORS[key] = Evaluator(job, full_length)
    return _EVALUATORS[key](impulse)


def run_sweep(
    jobs: list[SweepJob],
    workers: int | None = None,
    show_progress: bool = True,
    cache: str | Path | None = None,
    full_length: bool = False,
    on_result: Callable[[int, SweepResult], None] | None = None,
) -> list[SweepResult]:
    """Run all jobs' searches, their pushes in parallel processes (default: one per core).

    Each search starts from its stored bracket in ``cache`` (see
    :func:`~tulip_qp.sweep.evaluate.largest_impulse`), else from the result of the first listed job of its
    family (:func:`~tulip_qp.sweep.search.family`: the same controller and push
    in another contact mode or engine), waiting for it, else from the estimate. Every free process
    gets a push: first the next point of each search in the order of ``jobs``, then points a
    search may need later (the other end of its bracket, the halves of its bracket), round robin.
    The results are the same whatever ``workers`` and the timing: speculation only saves time.
    ``on_result(index, result)`` is called as each search ends; the progress bar counts runs
    against an estimated total.

    Raises
    ------
    ValueError
        If ``workers`` is not a positive integer.
    """
    if workers is not None:
        check_integer("sweep", "workers", workers, 1)
    workers = workers or os.cpu_count() or 1
    searches = [Search(job) for job in jobs]
    heads = {}  # family -> index of its first listed job
    for index, job in enumerate(jobs):
        heads.setdefault(family(job), index)
    finished: dict = {}  # family -> (low, high, setting) of its first listed job, once ended
    # read once: a search stores its own bracket when it ends, which must not change another's start
    stored = [stored_bracket(job, cache) if cache is not None else None for job in jobs]
    reported: set[int] = set()
    pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    bar = tqdm(total=0, desc="largest push", unit="run", disable=not show_progress)
    running: dict = {}
    try:
        while True:
            for index, search in enumerate(searches):  # start what can start, report what ended
                head = heads[family(search.job)]
                if search.bracket is None and (index == head or searches[head].done or stored[index]):
                    begin(search, stored[index], finished)
                if search.done and index not in reported:
                    reported.add(index)
                    _report(index, search, index == head, finished, cache, on_result, bar)
            active = [search for search in searches if search.bracket is not None and not search.done]
            if not active and len(reported) == len(searches):
                break
            waiting = sum(search.bracket is None for search in searches)
            bar.total = bar.n + sum(search.bracket.remaining() for search in active) + 7 * waiting
            bar.refresh()
            _dispatch(_pick(active, workers - len(running)), pool, running, full_length, bar)
            if pool is not None and running:
                _collect(running, bar)
    finally:
        bar.close()
        if pool is not None:
            for future in running:  # speculative pushes no search needs any more
                future.cancel()
            pool.shutdown(wait=True, cancel_futures=True)
    return [search.result() for search in searches]


def _report(index: int, search: Search, head: bool, finished: dict, cache, on_result, bar) -> None:
    """A search has ended: as its family's ``head`` (first listed job) its bracket is where the rest of
    the family starts (``finished``); its bracket is stored in ``cache``, its result given to ``on_result``."""
    if head:
        low, high, _ = search.final_bracket()
        config = search.job.config
        finished[family(search.job)] = (low, high, f"result on {config.contact} foot in {config.engine}")
    if cache is not None:
        search.store(cache)
    if on_result is not None:
        bar.clear()
        on_result(index, search.result())


def _dispatch(picked: list[tuple[Search, float]], pool, running: dict, full_length: bool, bar) -> None:
    """Run the ``picked`` (search, impulse) pushes: in this process without a ``pool``, else submitted to
    it and kept in ``running`` (future -> (search, impulse))."""
    for search, impulse in picked:
        search.bracket.running.add(impulse)
        if pool is None:
            outcome = _run_push(search.job, impulse, full_length)
            search.bracket.record(impulse, *outcome)
            bar.update(1)
        else:
            running[pool.submit(_run_push, search.job, impulse, full_length)] = (search, impulse)


def _collect(running: dict, bar) -> None:
    """Wait for the first of the ``running`` pushes (future -> (search, impulse)) to end; record every ended one."""
    done, _ = wait(list(running), return_when=FIRST_COMPLETED)
    for future in done:
        search, impulse = running.pop(future)
        bar.update(1)
        search.bracket.record(impulse, *future.result())


def _pick(active: list[Search], free: int) -> list[tuple[Search, float]]:
    """Up to ``free`` (search, impulse) pairs: every search's own next point in list order, then the
    points they may need later, round robin (a speculative point never runs before a needed one)."""
    if free <= 0:
        return []
    picked: list[tuple[Search, float]] = []
    for search in active:
        point = search.bracket.needed_now()
        if point is not None:
            picked.append((search, point))
            if len(picked) == free:
                return picked
    taken = {(id(search), point) for search, point in picked}
    wanted = [[p for p in s.bracket.next_points(3) if (id(s), p) not in taken] for s in active]
    for rank in range(3):
        for search, points in zip(active, wanted, strict=True):
            if rank < len(points):
                picked.append((search, points[rank]))
                if len(picked) == free:
                    return picked
    return picked
