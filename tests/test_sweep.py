"""The largest-push search: a start bracket verified at both ends, widened, bisected; and its outputs."""

import json
import math
import random
from concurrent.futures import Future
from dataclasses import asdict

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tulip_qp import sweep
from tulip_qp.limit_cache import stored_bracket
from tulip_qp.push import DEFAULT_SIGMA
from tulip_qp.search import GUARDS, BracketSearch
from tulip_qp.simulation import SimulationConfig
from tulip_qp.sweep import SweepJob, format_table, largest_impulse, write_csv, write_json


class Threshold:
    """Stands in for the simulator: recovers below a known impulse."""

    calls: list = []
    limit = 6.237

    def __init__(self, job, full_length=False):
        self.limit = Threshold.limit

    def __call__(self, impulse):
        Threshold.calls.append(impulse)
        return impulse <= self.limit, "fell" if impulse > self.limit else "ok", {"steps": 1}


def outcomes_below(limit):
    return lambda impulse: impulse <= limit


def run_search(search, recovers):
    while points := search.next_points(1):
        search.record(points[0], recovers(points[0]), "", {})
    return search


@settings(max_examples=200, deadline=None)
@given(
    limit=st.floats(0.05, 19.0),
    a=st.floats(0.1, 19.0),
    width=st.sampled_from([0.01, 0.02, 0.16, 0.5]),
)
def test_bracket_search_finds_the_edge_from_any_start(limit, a, width):
    """Whatever the start, a monotonic outcome ends in a recovered low and a fallen high within the tolerance,
    in about 2 log2(distance / width) + log2(width / tolerance) runs."""
    search = run_search(BracketSearch((a, a + width), 0.01, 20.0), outcomes_below(limit))
    path, (low, high, _), _ = search.walk()
    assert low <= limit < high and high - low <= 0.01 * (1 + 1e-9)
    assert low == 0.0 or search.outcomes[low][0]
    assert not search.outcomes[high][0]
    doublings = math.log2(abs(limit - a) / width + 2.0)
    assert len(path) <= 3 + 2 * math.ceil(doublings) + math.ceil(math.log2(width / 0.01)) + len(GUARDS)
    assert not search.guard_fell  # a monotonic outcome: every guard below the edge recovered


def test_a_stored_bracket_that_holds_costs_its_two_ends_and_the_guards():
    held = run_search(BracketSearch((6.23, 6.24), 0.01, 20.0), outcomes_below(6.237))
    assert held.walk()[0] == [6.23, 6.24, 1.56, 3.12, 4.67]  # both ends, then 25, 50, 75 % of the edge
    moved = run_search(BracketSearch((6.23, 6.24), 0.01, 20.0), outcomes_below(6.19))
    path, (low, high, _), _ = moved.walk()
    assert low <= 6.19 < high and len(path) <= 8 + len(GUARDS)


def test_a_fall_below_the_edge_is_found_by_a_guard_and_reported():
    """Not monotonic: pushes in (2.0, 3.5] fall although 6 N s is recovered. The guard at half the
    edge falls; the edge reported is the one below it, flagged."""
    search = run_search(BracketSearch((6.0, 6.16), 0.01, 20.0), lambda i: i <= 2.0 or 3.5 < i <= 6.1)
    path, (low, high, _), _ = search.walk()
    assert search.guard_fell and low <= 2.0 < high and high - low <= 0.01


def test_search_from_the_estimate_finds_the_edge(monkeypatch):
    monkeypatch.setattr(sweep.evaluate, "Evaluator", Threshold)
    Threshold.calls = []
    job = SweepJob("dipm", "vmc-ankle", tolerance=0.01)
    result = largest_impulse(job)
    assert result.max_impulse_Ns <= 6.237 < result.first_fall_Ns
    assert result.first_fall_Ns - result.max_impulse_Ns <= 0.01
    assert Threshold.calls[:2] == list(sweep.estimated_start(job))  # both ends of the start first
    assert result.start_from == "linear-pendulum estimate" and result.runs <= 7 + len(GUARDS)
    assert result.monotonic
    assert result.thesis_Ns == 7.82
    assert result.runs == len(Threshold.calls) == result.checks["steps"]


def test_the_thesis_column_is_only_for_the_thesis_simulation():
    """Table 7-3 was simulated on the DIPM's fixed foot, pushed forward at the trunk's CoM: no other row gets
    it, in either engine."""
    from tulip_qp.thesis import table_7_3_reference

    thesis = ("dipm", "vmc-ankle", "fixed", "push", 1, DEFAULT_SIGMA)
    assert table_7_3_reference(*thesis) == 7.82
    for index, other in enumerate(("tulip", "qp", "foot", 0.2, -1, 2 * DEFAULT_SIGMA)):
        assert table_7_3_reference(*thesis[:index], other, *thesis[index + 1 :]) is None


def test_a_stored_result_is_verified_at_both_ends(monkeypatch, tmp_path):
    """The second search of the same settings runs just the two ends of the first one's bracket, its
    guards' outcomes stored with it; a moved limit is found again from there, and guarded by runs."""
    monkeypatch.setattr(sweep.evaluate, "Evaluator", Threshold)
    job = SweepJob("dipm", "vmc-ankle")
    first = largest_impulse(job, cache=tmp_path)
    stored = stored_bracket(job, tmp_path)
    assert stored is not None and len(stored.guards) == len(GUARDS) and all(stored.guards.values())
    assert first.guards_from == "runs"
    Threshold.calls = []
    second = largest_impulse(job, cache=tmp_path)
    assert len(Threshold.calls) == second.runs == 2 and second.start_from == "stored result"
    assert second.guards_from == "stored result" and second.monotonic
    assert second.max_impulse_Ns == first.max_impulse_Ns
    monkeypatch.setattr(Threshold, "limit", 5.9)
    Threshold.calls = []
    moved = largest_impulse(job, cache=tmp_path)
    assert moved.max_impulse_Ns <= 5.9 < moved.first_fall_Ns <= 5.91
    assert moved.guards_from == "runs" and len(Threshold.calls) > 2 + len(GUARDS) - 1
    other = SweepJob("dipm", "vmc-ankle", sigma=0.02)  # other settings, another key
    assert stored_bracket(other, tmp_path) is None


def test_never_falling_reports_infinity(monkeypatch):
    class Never(Threshold):
        def __call__(self, impulse):
            return True, "ok", {}

    monkeypatch.setattr(sweep.evaluate, "Evaluator", Never)
    result = largest_impulse(SweepJob("dipm", "vmc-ankle", step=1.0, maximum=8.0))
    assert result.max_impulse_Ns == 8.0 and result.first_fall_Ns == float("inf")
    assert "never fell" in result.fall_reason
    # the table and the JSON say the limit is at least the maximum, not that it is the maximum
    assert "at least" in result.caveat and ">=8.00 Ns" in format_table([result])


def test_falling_at_every_push_says_the_limit_is_below_the_smallest(monkeypatch):
    class Always(Threshold):
        def __call__(self, impulse):
            return False, "fell", {}

    monkeypatch.setattr(sweep.evaluate, "Evaluator", Always)
    result = largest_impulse(SweepJob("dipm", "vmc-ankle"))
    assert result.max_impulse_Ns == 0.0 and 0.0 < result.first_fall_Ns <= 0.01
    assert "fell at every push" in result.caveat and f"<{result.first_fall_Ns:.2f} Ns" in format_table([result])
    monkeypatch.setattr(sweep.evaluate, "Evaluator", Threshold)
    assert largest_impulse(SweepJob("dipm", "vmc-ankle")).caveat == ""  # a closed bracket needs none


def test_real_sweep_and_files(tmp_path):
    """A coarse real search on dipm: a bracket around the fall, written to JSON and CSV."""
    result = largest_impulse(SweepJob("dipm", "vmc-ankle", step=0.5, tolerance=0.5))
    assert 5.0 <= result.max_impulse_Ns < result.first_fall_Ns <= 6.5  # README: 5.66
    assert result.first_fall_Ns - result.max_impulse_Ns <= 0.5
    assert result.checks["ankle_saturated_steps"] > 0  # vmc-ankle pushes the CoP to the toe and beyond
    assert result.checks["joint_range_exits"] == 0 and result.checks["min_normal_force_N"] > 0
    write_json([result], tmp_path / "r.json")
    rows = json.loads((tmp_path / "r.json").read_text())
    assert {"model", "controller", "push_frame", "push_model", "max_impulse_Ns", "start_from"} <= set(rows[0])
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

    def shutdown(self, wait=True, cancel_futures=False):
        pass

    def wait(self, futures, return_when):
        assert 0 < len(futures) <= self.max_workers  # never more pushes in flight than processes
        future = self.random.choice(futures)
        fn, args = future.task
        future.set_result(fn(*args))
        return {future}, set(futures) - {future}


@pytest.mark.parametrize("workers, seed", [(2, 0), (2, 1), (3, 2), (5, 3), (8, 4)])
def test_parallel_search_is_the_sequential_one_whatever_the_timing(monkeypatch, workers, seed):
    """The searched points, the run count and the checks do not depend on workers or completion order."""
    monkeypatch.setattr(sweep.schedule, "Evaluator", Threshold)
    monkeypatch.setattr(sweep.schedule, "_EVALUATORS", {})
    free_foot = SimulationConfig(contact="foot")
    jobs = [
        SweepJob("dipm", "vmc-ankle", step=0.5),
        SweepJob("dipm", "qp", step=0.7, maximum=5.0),
        SweepJob("dipm", "vmc-ankle", step=0.5, config=free_foot),  # starts from the first job's result
    ]
    Threshold.calls = []
    sequential = [asdict(result) for result in sweep.run_sweep(jobs, workers=1, show_progress=False)]
    assert sequential[0]["runs"] == sequential[0]["checks"]["steps"]
    assert sequential[1]["first_fall_Ns"] == math.inf and sequential[1]["max_impulse_Ns"] == 5.0
    assert sequential[2]["start_from"] == "result on fixed foot in pinocchio"
    assert sequential[2]["runs"] == 2 + len(GUARDS)
    pool = RandomOrderPool(seed)
    monkeypatch.setattr(sweep.schedule, "ProcessPoolExecutor", pool)
    monkeypatch.setattr(sweep.schedule, "wait", pool.wait)
    Threshold.calls = []
    parallel = [asdict(result) for result in sweep.run_sweep(jobs, workers=workers, show_progress=False)]
    assert parallel == sequential
    assert len(Threshold.calls) >= sum(row["runs"] for row in sequential)  # speculative pushes are not counted


def test_sweep_json_is_the_same_for_any_worker_count(tmp_path):
    """A real search in processes writes the same JSON with one or two workers, and twice with two.

    A 1 N s tolerance keeps it to three runs, one of them a widening and one a bisection: with two
    workers the search still runs speculative points that it then does not count."""
    job = SweepJob("dipm", "vmc-ankle", step=2.0, tolerance=1.0, config=SimulationConfig(settle_time=1.0))
    texts = []
    for index, workers in enumerate((1, 2, 2)):
        path = tmp_path / f"sweep_{index}.json"
        write_json(sweep.run_sweep([job], workers=workers, show_progress=False), path)
        texts.append(path.read_text())
    assert texts[0] == texts[1] == texts[2]
    (row,) = json.loads(texts[0])
    assert row["max_impulse_Ns"] < row["first_fall_Ns"] <= row["max_impulse_Ns"] + 1.0
    assert row["runs"] == 5  # the start (6.0, 8.0): 6.0 falls, 4.0 recovers, then 5.0; guards 1 and 2 (4.0 ran)


def test_an_edge_on_its_own_cone_is_counted_per_point():
    """The heel on its cone while the toe holds: counted per point, though the total force is inside."""
    from tulip_qp.sweep import edge_at_cone

    forces = np.array(
        [
            [7.0, 10.0, 0.0, 90.0],  # heel at mu f_z (mu 0.7), total 7 <= 0.7 * 100: the foot holds
            [1.0, 10.0, 1.0, 90.0],  # both inside their cones
            [0.5, 0.0, 1.0, 90.0],  # an unloaded heel cannot be on its cone
            [0.0, 50.0, -63.0, 90.0],  # the toe on its cone, pulling back
        ]
    )
    assert edge_at_cone(forces, 0.7).tolist() == [True, False, False, True]
