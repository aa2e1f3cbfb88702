"""Wall time of a 40-job atlas with 1 and 2 Dask workers, and the Dask path's overhead per job.

The 40 jobs: dipm, ``vmc-ankle`` and ``vmc-hip-ankle``, ten push heights (0.05 to 0.45 m above the
hip), forward and backward, coarse searches (scan step 4 N s up to 8 N s, tolerance 2 N s: three
pushes each, about 3 s of one core per job). Measured, each from an empty cache:

- ``direct``: the 40 searches called one by one in this process (:func:`tulip_qp.sweep.largest_impulse`);
- ``dask, N workers``: the atlas on a fresh ``LocalCluster`` of N worker processes
  (:func:`tulip_qp.atlas.run.run_atlas`), its start-up timed apart.

Overhead per job = (atlas wall time with 1 worker - direct wall time) / 40: submission, transfer,
scheduling, the cache writes, and the worker's first imports. Also the same from the workers' own
compute times (wall time - their sum) / 40. The CPU times show how much of the machine the run had::

    python benchmarks/bench_atlas.py [--json results/atlas/bench_atlas.json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
from pathlib import Path

from tulip_qp.atlas.grid import build_grid
from tulip_qp.atlas.run import dask_client, run_atlas
from tulip_qp.sweep import largest_impulse

HEIGHTS = [f"{0.05 + 0.04444444 * index:.3f}" for index in range(10)]
COARSE = {"step": 4.0, "maximum": 8.0, "tolerance": 2.0}


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", default=None, help="write the measurements to this file")
    args = parser.parse_args()
    jobs = build_grid(
        ["dipm"], ["vmc-ankle", "vmc-hip-ankle"], HEIGHTS, ["forward", "backward"], ["table-7-2"], **COARSE
    )
    report: dict = {"jobs": len(jobs), "cores": os.cpu_count(), "load_average_before": os.getloadavg()}
    start, cpu = time.perf_counter(), time.process_time()
    direct = [largest_impulse(job.sweep_job()) for job in jobs]
    report["direct"] = {"wall_s": time.perf_counter() - start, "cpu_s": time.process_time() - cpu}
    print(f"direct: {report['direct']['wall_s']:.1f} s", flush=True)
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as cache:
            start, children = time.perf_counter(), _children_cpu()
            with dask_client(workers=workers) as client:
                started = time.perf_counter() - start
                run = run_atlas(jobs, Path(cache), client, show_progress=False)
            compute = sum(record["compute_s"] for record in run.records)
            assert [record["result"]["max_impulse_Ns"] for record in run.records] == [
                result.max_impulse_Ns for result in direct
            ]
            report[f"dask_{workers}"] = {
                "start_s": started,
                "wall_s": run.wall_s,
                "workers_compute_s": compute,
                "workers_cpu_s": _children_cpu() - children,
            }
        print(f"dask, {workers} workers: start {started:.1f} s, atlas {run.wall_s:.1f} s", flush=True)
    one = report["dask_1"]
    report["overhead_per_job_s"] = (one["wall_s"] - report["direct"]["wall_s"]) / len(jobs)
    report["overhead_per_job_from_compute_s"] = (one["wall_s"] - one["workers_compute_s"]) / len(jobs)
    report["speed_up_2_workers"] = one["wall_s"] / report["dask_2"]["wall_s"]
    report["load_average_after"] = os.getloadavg()
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text + "\n")


if __name__ == "__main__":
    main()
