"""tulip-qp bound: JSON fields, the disk cache the main job reads, clear errors without CasADi or IPOPT."""

import json
import sys

import pytest

from tulip_qp.cli import main
from tulip_qp.optimal.backend import CASADI_MISSING, IPOPT_MISSING
from tulip_qp.optimal.cache import (
    BoundNotCachedError,
    cache_key,
    limit_bounds,
    load_trajectory,
    percent_of_limit,
)
from tulip_qp.optimal.settings import BoundSettings

COARSE = ["--grid-ms", "10", "--horizon", "0.6", "--no-certify", "--no-sensitivity", "--quiet"]


def test_bound_json_and_cache_round_trip(tmp_path):
    pytest.importorskip("casadi")
    for hip in ("free", "locked"):
        out = tmp_path / f"{hip}.json"
        argv = ["bound", "--model", "dipm", "--hip", hip, "--json", str(out), "--bound-dir", str(tmp_path), *COARSE]
        assert main(argv) == 0
        record = json.loads(out.read_text())
        for key in ("model", "hip", "push_frame", "sigma_s", "bound_Ns", "certified_Ns", "grid", "solver_status"):
            assert key in record
        assert record["wall_s"] > 0 and record["grid"]["step_s"] == 0.01
        assert record["solver_status"] == "Solve_Succeeded"
        # the optimum's active constraints in the controllers' names: a push at the bound saturates the ankle
        assert "ankle_pitch torque max" in record["active_constraints"]
    bounds = limit_bounds("dipm", directory=tmp_path)
    assert bounds["free"]["bound_Ns"] > bounds["locked"]["bound_Ns"] > 0
    assert percent_of_limit("qp-ankle", bounds["locked"]["bound_Ns"] / 2, bounds) == pytest.approx(50.0)
    assert percent_of_limit("qp", bounds["free"]["bound_Ns"], bounds) == pytest.approx(100.0)
    trajectory = load_trajectory(BoundSettings(model="dipm", hip="free"), tmp_path)
    assert trajectory.impulse == pytest.approx(bounds["free"]["bound_Ns"]) and trajectory.q.shape[1] == 2


def test_missing_bound_names_the_command(tmp_path):
    with pytest.raises(BoundNotCachedError, match="run tulip-qp bound --model tulip --hip free --sigma 0.02"):
        limit_bounds("tulip", sigma=0.02, directory=tmp_path)


def test_cache_key_follows_the_urdf_bytes_and_the_push(tmp_path):
    from tulip_qp.model import URDF_DIR

    copy = tmp_path / "dipm.urdf"
    copy.write_text((URDF_DIR / "dipm.urdf").read_text())
    assert cache_key(BoundSettings(model=str(copy))) == cache_key(BoundSettings(model="dipm"))
    copy.write_text((URDF_DIR / "dipm.urdf").read_text() + " ")
    assert cache_key(BoundSettings(model=str(copy))) != cache_key(BoundSettings(model="dipm"))
    assert cache_key(BoundSettings(sigma=0.02)) != cache_key(BoundSettings())
    assert cache_key(BoundSettings(hip="locked")) != cache_key(BoundSettings())


def test_without_casadi_the_command_says_how_to_install_it(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "casadi", None)
    assert main(["bound", "--model", "dipm"]) == 2
    err = capsys.readouterr().err
    assert CASADI_MISSING in err and "Traceback" not in err


def test_without_ipopt_the_command_says_so(monkeypatch, capsys):
    casadi = pytest.importorskip("casadi")
    monkeypatch.setattr(casadi, "has_nlpsol", lambda name: False)
    assert main(["bound", "--model", "dipm"]) == 2
    assert IPOPT_MISSING in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["bound", "--grid-ms", "0"], "--grid-ms values must be between 1 and 100 ms, got 0"),
        (["bound", "--sigma", "-1"], "bound sigma must be a finite number > 0, got -1.0"),
        (["bound", "--model", "missing.urdf"], "missing.urdf"),
        (["bound", "--push-frame", "nose"], "push frame 'nose' not found"),
    ],
)
def test_bad_input_is_one_clear_line(argv, message, capsys):
    pytest.importorskip("casadi")
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_the_main_jobs_limit_table_reads_the_bound_freed_later(tmp_path):
    """A stored bound with its ``reaction`` re-solve (examples/reaction_bound.py) gives the main job's last
    table a second percentage; one without shows ``-``."""
    import shutil
    from types import SimpleNamespace

    from tulip_qp.compare import limit_table
    from tulip_qp.optimal.cache import cache_path, store_reaction

    for hip in ("free", "locked"):
        source = cache_path(BoundSettings(model="dipm", hip=hip))
        shutil.copy(source, tmp_path / source.name)
    record = json.loads((tmp_path / cache_path(BoundSettings(model="dipm", hip="free")).name).read_text())
    record.pop("reaction", None)
    (tmp_path / cache_path(BoundSettings(model="dipm", hip="free")).name).write_text(json.dumps(record))
    store_reaction(BoundSettings(model="dipm", hip="free"), {"force_N": 10.0, "bound_Ns": 6.0}, tmp_path)
    bounds = {"dipm": limit_bounds("dipm", directory=tmp_path)}
    bounds["dipm"]["locked"].pop("reaction", None)
    row = {"model": "dipm", "contact": "fixed", "engine": "pinocchio", "max_impulse_Ns": 5.4}
    results = [SimpleNamespace(controller="qp", **row), SimpleNamespace(controller="qp-ankle", **row)]
    lines = limit_table(results, bounds).splitlines()
    assert lines[1].split()[-3:] == ["10", "N", "90.0%"]  # 5.4 of the 6.0 N s freed at 10 N
    assert lines[2].split()[-2:] == ["-", "-"]
