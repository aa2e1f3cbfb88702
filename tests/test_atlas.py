"""The push-recovery atlas (``tulip-qp atlas``) and pushes at a height above the hip.

The atlas tests run a real Dask ``LocalCluster`` of two worker processes, started once for the
module. Searches are coarse (start bracket 2 N s wide, up to 8 N s, tolerance 2 N s: two pushes
each, from the estimate's (6, 8) N s) so that the file runs in seconds; what is tested is that the
atlas is the searches, not their precision.
"""

import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, replace

import numpy as np
import pytest

from tulip_qp.atlas.cache import cache_file, job_key, load_entry
from tulip_qp.atlas.grid import build_grid
from tulip_qp.atlas.run import dask_client, run_atlas
from tulip_qp.atlas.table import atlas_rows, ranking, write_csv
from tulip_qp.cli import main
from tulip_qp.model import ModelError, load_robot, resolve_urdf
from tulip_qp.push import GaussianPush, PushApplicator, push_height, trunk_extent
from tulip_qp.sweep import SweepJob, largest_impulse

COARSE = {"step": 2.0, "maximum": 8.0, "tolerance": 2.0}


# --- pushes at a height above the hip ----------------------------------------------------------


def _generalised_force(robot, frame, q):
    data = robot.data()
    return PushApplicator(robot, GaussianPush(1.0, frame=frame)).generalised_force(data, q, 10.0)


@pytest.mark.parametrize("model, height", [("dipm", 0.25), ("tulip", 0.365)])
def test_a_height_is_the_point_on_the_trunk_axis(model, height):
    """The URDFs' ``push`` frames sit on the trunk's axis (dipm at its CoM): a height there is the same push."""
    robot = load_robot(model)
    q = np.random.default_rng(1).uniform(-0.5, 0.5, robot.nq)
    expected = _generalised_force(robot, "push", q)
    for frame in (height, str(height)):
        assert np.allclose(_generalised_force(robot, frame, q), expected, atol=1e-12)
    data = robot.data()
    import pinocchio as pin

    pin.forwardKinematics(robot.model, data, q)
    applicator = PushApplicator(robot, GaussianPush(1.0, frame=0.1))
    hip = data.oMi[robot.trunk_joint]
    assert np.allclose(applicator.point_world(data), hip.act(np.array([0.0, 0.0, 0.1])))


def test_trunk_extent_is_the_trunk_box(dipm, tulip):
    """Both URDFs draw the trunk as a 0.499 m box from the hip up."""
    for robot in (dipm, tulip):
        assert trunk_extent(robot) == pytest.approx((0.0, 0.499))


@pytest.mark.parametrize("height", [0.5, -0.01, float("nan"), "0.6"])
def test_a_height_off_the_trunk_is_an_error_naming_it(dipm, height):
    with pytest.raises(ModelError, match=rf"push height {float(height)} m above the hip is outside the trunk"):
        PushApplicator(dipm, GaussianPush(1.0, frame=height))


def test_frames_keep_their_meaning(dipm, tmp_path):
    """Existing push points are unchanged, and a frame whose name reads as a number is that frame."""
    assert np.allclose(PushApplicator(dipm, GaussianPush(1.0, frame="trunk_com")).point, dipm.trunk_com_offset)
    assert np.allclose(PushApplicator(dipm, GaussianPush(1.0)).point, 0.0)
    with pytest.raises(ModelError, match="push frame 'nose' not found"):
        PushApplicator(dipm, GaussianPush(1.0, frame="nose"))
    text = resolve_urdf("dipm").read_text().replace('<link name="push"/>', '<link name="push"/><link name="0.1"/>')
    text = text.replace(
        "</robot>",
        '<joint name="f" type="fixed"><parent link="trunk"/><child link="0.1"/>'
        '<origin xyz="0 0 0.4" rpy="0 0 0"/></joint></robot>',
    )
    (tmp_path / "numbered.urdf").write_text(text)
    robot = load_robot(tmp_path / "numbered.urdf")
    applicator = PushApplicator(robot, GaussianPush(1.0, frame="0.1"))
    assert robot.model.frames[applicator.frame_id].name == "0.1" and np.allclose(applicator.point, 0.0)
    assert push_height("0.1") == 0.1 and push_height("push") is None and push_height(True) is None


def test_a_trunk_without_geometry_refuses_a_height(tmp_path):
    text = resolve_urdf("dipm").read_text()
    start = text.index("<visual>", text.index('<link name="trunk">'))
    text = text[:start] + text[text.index("</visual>", start) + len("</visual>") :]
    (tmp_path / "bare.urdf").write_text(text)
    robot = load_robot(tmp_path / "bare.urdf")
    with pytest.raises(ModelError, match="link 'trunk' has no box, cylinder or sphere geometry"):
        PushApplicator(robot, GaussianPush(1.0, frame=0.2))
    PushApplicator(robot, GaussianPush(1.0, frame="push"))  # frames need no geometry


def test_sweep_job_takes_a_height():
    assert SweepJob("dipm", "vmc-ankle", push_frame=0.3).push_frame == 0.3
    for bad in (float("nan"), True, None):
        with pytest.raises(ValueError, match="push"):
            SweepJob("dipm", "vmc-ankle", push_frame=bad)


# --- the grid and the command line's checks ----------------------------------------------------


def test_grid_order_heights_and_gains():
    jobs = build_grid(
        ["dipm"], ["vmc-ankle", "qp"], ["0.1", "push"], ["forward", "backward"], ["table-7-2", "table-9-1"]
    )
    # a VMC job per gain preset, the QP once per cell
    assert len(jobs) == 2 * 2 * 2 + 2 * 2
    assert [(job.gains, job.direction, job.push_point) for job in jobs[:4]] == [
        ("table-7-2", 1, 0.1),
        ("table-7-2", 1, "push"),
        ("table-7-2", -1, 0.1),
        ("table-7-2", -1, "push"),
    ]
    assert {job.push_height_m for job in jobs} == {0.1, 0.25}
    assert jobs[-1].controller == "qp" and jobs[-1].gains == "" and jobs[-1].solver == "daqp"
    assert len({job_key(job) for job in jobs}) == len(jobs)


ATLAS = ["atlas", "--models", "dipm", "--controllers", "vmc-ankle", "--quiet"]
BAD = {
    "--push-heights off the trunk": (["--push-heights", "0.6"], ["--push-heights 0.6", "outside the trunk"]),
    "--push-heights not on the trunk": (["--push-heights", "toe"], ["--push-heights toe", "not on the trunk"]),
    "--push-heights no frame": (["--push-heights", "nose"], ["--push-heights nose", "'nose' not found"]),
    "--push-heights twice": (["--push-heights", "0.2", "0.20"], ["--push-heights 0.2", "twice"]),
    "--models": (["--models", "nowhere.urdf"], ["--models nowhere.urdf"]),
    "--controllers": (["--controllers", "pid"], ["--controllers", "'pid'"]),
    "--directions": (["--directions", "up"], ["--directions", "'up'"]),
    "--gain-sets": (["--gain-sets", "table-1"], ["--gain-sets", "'table-1'"]),
    "--solver": (["--controllers", "qp", "--solver", "nosuch"], ["--solver nosuch"]),
    "--step": (["--step", "0"], ["step", "0.0"]),
    "--max-impulse": (["--max-impulse", "nan"], ["max impulse", "nan"]),
    "--timeout": (["--timeout", "0"], ["--timeout", "0.0"]),
    "--workers": (["--workers", "0"], ["--workers", "0"]),
    "--workers with --scheduler": (["--workers", "2", "--scheduler", "tcp://x:1"], ["--workers 2", "--scheduler"]),
    "--out a file": (["--out", "FILE"], ["--out", "FILE"]),
}


@pytest.mark.parametrize("argv, words", list(BAD.values()), ids=list(BAD))
def test_bad_option_is_one_clear_line(argv, words, tmp_path, capsys):
    (tmp_path / "file").write_text("")
    argv = [*ATLAS, "--out", str(tmp_path / "out"), *argv]
    argv = [str(tmp_path / "file") if arg == "FILE" else arg for arg in argv]
    words = [str(tmp_path / "file") if word == "FILE" else word for word in words]
    try:
        code = main(argv)
    except SystemExit as exit_info:
        code = exit_info.code
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "tulip-qp atlas: error: " in err, err
    for word in words:
        assert word in err, err


def test_without_dask_the_command_says_what_to_install(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)
    assert main([*ATLAS, "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err == "tulip-qp atlas: error: tulip-qp atlas needs Dask: pip install -e '.[atlas]'\n"


# --- the atlas on a real LocalCluster ----------------------------------------------------------


@pytest.fixture(scope="module")
def client():
    """The command's own local cluster: two worker processes."""
    pytest.importorskip("distributed")
    with dask_client(workers=2) as client:
        yield client


@pytest.fixture(scope="module")
def grid():
    """2 x 2: two controllers, two push points (a height and the URDF's frame), forward, coarse searches."""
    return build_grid(["dipm"], ["vmc-ankle", "vmc-hip-ankle"], ["0.1", "push"], ["forward"], ["table-7-2"], **COARSE)


@pytest.fixture(scope="module")
def first_run(client, grid, tmp_path_factory):
    """The grid's atlas and, computed in this process meanwhile, the same searches one by one."""
    cache = tmp_path_factory.mktemp("atlas") / "cache"
    with ThreadPoolExecutor(1) as pool:
        atlas = pool.submit(run_atlas, grid, cache, client, show_progress=False)
        one_by_one = [asdict(largest_impulse(job.sweep_job())) for job in grid]
        return cache, atlas.result(), one_by_one


def test_the_atlas_is_the_searches_one_by_one(grid, first_run):
    _, run, one_by_one = first_run
    assert (run.computed, run.cached, run.failed) == (4, 0, 0)
    for job, record, expected in zip(grid, run.records, one_by_one, strict=True):
        assert record["job"] == job and record["status"] == "ok"
        assert record["result"] == expected
    impulses = [record["result"]["max_impulse_Ns"] for record in run.records]
    assert all(4.0 <= impulse < 8.0 for impulse in impulses)


def test_an_interrupted_atlas_resumes_and_a_rerun_is_free(client, grid, first_run, tmp_path):
    cache, run, _ = first_run
    rows = atlas_rows(run.records)
    cache_file(cache, grid[3]).unlink()  # as if interrupted before the last search finished
    resumed = run_atlas(grid, cache, client, show_progress=False)
    assert (resumed.computed, resumed.cached) == (1, 3)
    again = run_atlas(grid, cache, client, show_progress=False)
    assert (again.computed, again.cached) == (0, 4)
    # the same rows, but for the compute time of the search that ran again
    again_rows = atlas_rows(again.records)
    for first, second, third in zip(rows, atlas_rows(resumed.records), again_rows, strict=True):
        assert {**first, "compute_s": 0} == {**second, "compute_s": 0} == {**third, "compute_s": 0}
    # and the same file from computed and from cached results, but for the last column, compute_s
    texts = [write_csv(table, tmp_path / f"{index}.csv").read_text() for index, table in enumerate((rows, again_rows))]
    first_lines, again_lines = ([line.rsplit(",", 1)[0] for line in text.splitlines()] for text in texts)
    assert first_lines == again_lines and texts[0].splitlines()[0].endswith(",compute_s")
    assert load_entry(cache, replace(grid[0], tolerance=1.0)) is None  # other settings: another key
    entry = cache_file(cache, grid[0])
    text = entry.read_text()
    entry.write_text(text[: len(text) // 2])  # a damaged entry is no entry (the writer renames whole files)
    assert load_entry(cache, grid[0]) is None
    entry.write_text(text)


def test_a_failing_job_is_recorded_not_fatal(client, grid, first_run, tmp_path):
    cache = first_run[0]
    broken = replace(grid[0], push_point="nose")
    run = run_atlas([broken, grid[0]], cache, client, show_progress=False)
    assert [record["status"] for record in run.records] == ["error", "ok"] and run.failed == 1
    assert "ModelError" in run.records[0]["error"] and "push frame 'nose' not found" in run.records[0]["error"]
    assert not cache_file(cache, broken).exists()  # a failure runs again next time
    timed_out = run_atlas([replace(grid[2], step=8.0)], tmp_path / "late", client, timeout=1e-6, show_progress=False)
    assert timed_out.records[0]["status"] == "timeout" and "not done after" in timed_out.records[0]["error"]
    rows = atlas_rows(run.records + timed_out.records)
    write_csv(rows, tmp_path / "atlas.csv")
    text = (tmp_path / "atlas.csv").read_text()
    assert "push frame 'nose' not found" in text and ",timeout," in text
    entries = ranking(rows)
    assert [(entry["label"], entry["cells"]) for entry in entries] == [
        ("vmc-ankle table-7-2", "1/2"),
        ("vmc-hip-ankle table-7-2", "0/1"),
    ]


def test_the_command_writes_table_ranking_and_figures(client, first_run, capsys):
    """The command on the cached grid, on a running scheduler: nothing computed, every output written."""
    out = first_run[0].parent
    argv = ["atlas", "--models", "dipm", "--controllers", "vmc-ankle", "vmc-hip-ankle", "--push-heights", "0.1"]
    argv += ["push", "--directions", "forward", "--step", "2", "--max-impulse", "8", "--tolerance", "2"]
    assert main([*argv, "--scheduler", client.scheduler.address, "--quiet", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "4 jobs, 0 computed, 4 from the cache, 0 failed" in printed
    lines = (out / "atlas.csv").read_text().splitlines()
    assert len(lines) == 5 and lines[0].startswith("model,controller,gains,push_point,push_height_m,direction,")
    assert lines[1].startswith("dipm,vmc-ankle,table-7-2,0.1,0.1,forward,")
    for name in ("ranking.md", "run.json", "impulse_vs_height.png", "heatmap_dipm.png"):
        assert (out / name).stat().st_size > 0


def test_bound_columns_read_the_stored_bounds(tmp_path):
    """``--bound``: a stored bound of the job's hip mode and push gives the percentage; a missing one, its command."""
    from tulip_qp.atlas.bound import bound_columns
    from tulip_qp.optimal.cache import cache_path
    from tulip_qp.optimal.settings import BoundSettings

    ankle, lunge = build_grid(["dipm"], ["vmc-ankle", "qp"], ["0.2"], ["backward"], ["table-7-2"])
    stored = BoundSettings(model="dipm", hip="locked", push_frame="0.2", direction=-1)
    cache_path(stored, tmp_path).write_text('{"bound_Ns": 8.0, "certified_Ns": 7.9}')
    records = [{"job": job, "status": "ok", "result": {"max_impulse_Ns": 6.0}} for job in (ankle, lunge)]
    found, missing = bound_columns(records, tmp_path)
    assert found == {
        "bound_hip": "locked",
        "bound_Ns": 8.0,
        "certified_bound_Ns": 7.9,
        "percent_of_bound": 75.0,
        "bound_note": "",
    }
    assert missing["bound_hip"] == "free" and missing["bound_Ns"] is None
    assert "tulip-qp bound --model dipm --hip free --push-frame 0.2 --direction backward" in missing["bound_note"]
