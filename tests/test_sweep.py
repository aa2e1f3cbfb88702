"""The largest-push search: scan then bisection, and its outputs."""

import json

import pytest

from tulip_qp import sweep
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


def test_parallel_search_agrees_with_sequential():
    job = SweepJob("dipm", "vmc-ankle", step=2.0, tolerance=0.25)
    sequential = largest_impulse(job)
    (parallel,) = sweep.run_sweep([job], workers=2, show_progress=False)
    assert parallel.max_impulse_Ns < parallel.first_fall_Ns <= parallel.max_impulse_Ns + 0.25
    assert abs(parallel.max_impulse_Ns - sequential.max_impulse_Ns) <= 0.25
