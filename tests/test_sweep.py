"""The largest-push search: scan then bisection, and its outputs."""

import json
import math
import random
from concurrent.futures import Future
from dataclasses import asdict

import pytest

from tulip_qp import sweep
from tulip_qp.simulation import SimulationConfig
from tulip_qp.sweep import SweepJob, largest_impulse, write_csv, write_json


class Threshold:
    """Stands in for the simulator: recovers below a known impulse."""

    calls: list = []

    def __init__(self, job):
        self.limit = 6.237

    def __call__(self, impulse):
        Threshold.calls.append(impulse)
        return impulse <= self.limit, "fell" if impulse > self.limit else "ok", {"steps": 1}


def test_scan_then_bisection_finds_the_edge(monkeypatch):
    monkeypatch.setattr(sweep, "_Evaluator", Threshold)
    Threshold.calls = []
    result = largest_impulse(SweepJob("dipm", "vmc-ankle", step=0.5, tolerance=0.01))
    assert result.max_impulse_Ns <= 6.237 < result.first_fall_Ns
    assert result.first_fall_Ns - result.max_impulse_Ns <= 0.01
    assert Threshold.calls[:13] == pytest.approx([0.5 * k for k in range(1, 14)])  # coarse scan up to 6.5
    assert result.thesis_Ns == 7.82
    assert result.runs == len(Threshold.calls) == result.checks["steps"]


def test_never_falling_reports_infinity(monkeypatch):
    class Never(Threshold):
        def __call__(self, impulse):
            return True, "ok", {}

    monkeypatch.setattr(sweep, "_Evaluator", Never)
    result = largest_impulse(SweepJob("dipm", "vmc-ankle", step=1.0, maximum=3.0))
    assert result.max_impulse_Ns == 3.0 and result.first_fall_Ns == float("inf")


def test_real_sweep_and_files(tmp_path):
    """A coarse real search on dipm: a bracket around the fall, written to JSON and CSV."""
    result = largest_impulse(SweepJob("dipm", "vmc-ankle", step=2.0, tolerance=0.5))
    assert 4.0 <= result.max_impulse_Ns < result.first_fall_Ns <= 8.0
    assert result.first_fall_Ns - result.max_impulse_Ns <= 0.5
    assert result.checks["ankle_saturated_steps"] > 0  # vmc-ankle pushes the CoP to the toe and beyond
    assert result.checks["joint_range_exits"] == 0 and result.checks["min_normal_force_N"] > 0
    write_json([result], tmp_path / "r.json")
    rows = json.loads((tmp_path / "r.json").read_text())
    assert {"model", "controller", "push_frame", "push_model", "max_impulse_Ns"} <= set(rows[0])
    write_csv([result], tmp_path / "r.csv")
    assert "max_impulse_Ns" in (tmp_path / "r.csv").read_text().splitlines()[0]


class RandomOrderPool:
    """Stands in for the process pool: runs a push only when ``wait`` picks it, in a seeded random order."""

    def __init__(self, seed):
        self.random = random.Random(seed)

    def __call__(self, max_workers):
        self.max_workers = max_workers
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, fn, *args):
        future = Future()
        future.task = (fn, args)
        return future

    def wait(self, futures, return_when):
        assert 0 < len(futures) <= self.max_workers  # never more pushes in flight than processes
        future = self.random.choice(futures)
        fn, args = future.task
        future.set_result(fn(*args))
        return {future}, set(futures) - {future}


@pytest.mark.parametrize("workers, seed", [(2, 0), (2, 1), (3, 2), (5, 3), (8, 4)])
def test_parallel_search_is_the_sequential_one_whatever_the_timing(monkeypatch, workers, seed):
    """The searched points, the run count and the checks do not depend on workers or completion order."""
    monkeypatch.setattr(sweep, "_Evaluator", Threshold)
    monkeypatch.setattr(sweep, "_EVALUATORS", {})
    jobs = [SweepJob("dipm", "vmc-ankle", step=0.5), SweepJob("dipm", "qp", step=0.7, maximum=5.0)]
    Threshold.calls = []
    sequential = [asdict(largest_impulse(job)) for job in jobs]
    assert sequential[0]["runs"] == sequential[0]["checks"]["steps"]
    assert sequential[1]["first_fall_Ns"] == math.inf and sequential[1]["runs"] == 7  # 0.7 ... 4.9
    pool = RandomOrderPool(seed)
    monkeypatch.setattr(sweep, "ProcessPoolExecutor", pool)
    monkeypatch.setattr(sweep, "wait", pool.wait)
    Threshold.calls = []
    parallel = [asdict(result) for result in sweep.run_sweep(jobs, workers=workers, show_progress=False)]
    assert parallel == sequential
    assert len(Threshold.calls) >= sum(row["runs"] for row in sequential)  # speculative pushes are not counted


def test_sweep_json_is_the_same_for_any_worker_count(tmp_path):
    """A real search in processes writes the same JSON with one or two workers, and twice with two."""
    job = SweepJob("dipm", "vmc-ankle", step=2.0, tolerance=0.5, config=SimulationConfig(settle_time=1.0))
    texts = []
    for index, workers in enumerate((1, 2, 2)):
        path = tmp_path / f"sweep_{index}.json"
        write_json(sweep.run_sweep([job], workers=workers, show_progress=False), path)
        texts.append(path.read_text())
    assert texts[0] == texts[1] == texts[2]
    (row,) = json.loads(texts[0])
    assert row["max_impulse_Ns"] < row["first_fall_Ns"] <= row["max_impulse_Ns"] + 0.5
    assert row["runs"] == 5  # 2, 4, 6 (the first fall), then 5 and 5.5 or 4.5
