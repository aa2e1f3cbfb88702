"""The command line: help on every subcommand, JSON output, clear errors."""

import json
import subprocess
import sys

import pytest

from tulip_qp.cli import build_parser, main
from tulip_qp.run_log import RunLog


def subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)


@pytest.mark.parametrize("command", subcommands())
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    assert "--json" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["simulate", "--model", "missing.urdf"], "missing.urdf"),
        (["simulate", "--impulse", "-3"], "push impulse must be a finite number in [0, 100] N s, got -3.0"),
        (["simulate", "--push-frame", "nose"], "push frame 'nose' not found"),
        (["info", "--model", "nowhere/robot.urdf"], "nowhere/robot.urdf"),
        (
            ["simulate", "--contact", "foot", "--friction", "nan"],
            "simulation friction must be a finite number in (0, 10]",
        ),
        (
            ["simulate", "--contact", "foot", "--friction", "0"],
            "simulation friction must be a finite number in (0, 10]",
        ),
        (["simulate", "--substeps", "0"], "simulation substeps must be an integer in [1, 1000]"),
        (
            ["simulate", "--engine", "mujoco", "--push-model", "thesis-printed"],
            "supports only push model 'force', got 'thesis-printed'",
        ),
        (
            ["simulate", "--contact", "foot", "--push-model", "thesis-printed"],
            "supports only push model 'force', got 'thesis-printed'",
        ),
        (["simulate", "--disturbance", "rod", "--peak", "40"], "--peak does not apply to the rod"),
        (["simulate", "--disturbance", "rod", "--impulse", "30"], "rod impulse must be in"),
        (["simulate", "--sensing-seed", "-1"], "simulation sensing_seed must be an integer >= 0, got -1"),
        (["sweep", "--disturbance", "rod", "--max-impulse", "30"], "beyond what the rod's"),
        (["experiment", "--workers", "0"], "sweep workers must be an integer >= 1, got 0"),
    ],
)
def test_bad_input_is_one_clear_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_simulate_on_a_free_foot_reports_the_foot(tmp_path, capsys):
    summary = tmp_path / "run.json"
    argv = ["simulate", "--model", "dipm", "--controller", "vmc-ankle", "--impulse", "7", "--contact", "foot"]
    assert main([*argv, "--json", str(summary)]) == 0
    data = json.loads(summary.read_text())
    assert data["recovered"] is False and "foot tipped over" in data["reason"]
    assert data["impulse_Ns"] == pytest.approx(7.0)
    assert data["max_foot_pitch_rad"] > 0.19 and data["max_sole_lift_m"] > 0.02
    assert "(gaussian): fell - foot tipped over" in capsys.readouterr().out


def test_python_dash_m_entry_point():
    result = subprocess.run(
        [sys.executable, "-m", "tulip_qp", "info", "--model", "tulip", "--json", "-"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(result.stdout)["mass_kg"] == pytest.approx(17.94)


def test_simulate_an_experiment_grade_rod_hit_writes_log_and_json(tmp_path, capsys):
    """Also the run log (``--out``) and the summary of a recovered run, in JSON and on stdout."""
    out, summary = tmp_path / "run.npz", tmp_path / "run.json"
    argv = ["simulate", "--model", "tulip", "--controller", "vmc-ankle", "--gains", "table-9-1", "--impulse", "3"]
    argv += ["--disturbance", "rod", "--contact", "foot", "--actuator", "sea", "--sensing", "thesis"]
    assert main([*argv, "--log", str(out), "--json", str(summary)]) == 0
    data = json.loads(summary.read_text())
    # the rod delivers more than its eq. 8-6 impulse: it does not stop dead on the robot
    assert data["recovered"] is True and 3.1 < data["impulse_Ns"] < 3.6
    log = RunLog.load(out)
    assert data["log"] == str(out) and len(log.t) == data["steps"] and log.summary()["impulse_Ns"] == data["impulse_Ns"]
    printed = capsys.readouterr().out
    assert "(rod): recovered" in printed and f"log written to {out}" in printed


@pytest.mark.parametrize(
    "argv",
    [["sweep", "--control", "qp"], ["atlas", "--out", "atlas_out", "--controller", "qp"], ["simulate", "--impul", "1"]],
)
def test_an_abbreviated_option_is_refused_not_guessed(argv, capsys):
    """``--controller`` must not quietly stand for ``--controllers`` (argparse's abbreviations are off)."""
    from tulip_qp.cli import build_parser

    with pytest.raises(SystemExit) as stop:
        build_parser().parse_args(argv)
    assert stop.value.code == 2
    assert "unrecognized arguments" in capsys.readouterr().err


def test_sweep_json_dash_is_standard_output(monkeypatch, capsys, tmp_path):
    """``sweep --json -`` prints the JSON on standard output (the table on standard error), no file ``-``."""
    import json

    from tulip_qp import sweep
    from tulip_qp.cli import main

    class Threshold:
        def __init__(self, job, full_length=False):
            pass

        def __call__(self, impulse):
            return impulse <= 5.0, "fell" if impulse > 5.0 else "ok", {}

    monkeypatch.setattr(sweep.schedule, "Evaluator", Threshold)
    monkeypatch.chdir(tmp_path)
    argv = ["sweep", "--models", "dipm", "--controllers", "vmc-ankle", "--quiet", "--workers", "1", "--json", "-"]
    assert main([*argv, "--no-cache"]) == 0
    out, err = capsys.readouterr()
    rows = json.loads(out)
    assert rows[0]["max_impulse_Ns"] == 5.0 and "max impulse" in err
    assert not (tmp_path / "-").exists()


def test_an_option_no_chosen_controller_takes_is_named_as_ignored(capsys):
    """``--body-point`` is the VMC's, ``--solver`` the QP's: said on stderr when nothing takes them."""
    from tulip_qp.cli import build_parser, warn_unused_options

    def warnings(*argv: str) -> str:
        args = build_parser().parse_args(["simulate", "--model", "dipm", *argv])
        warn_unused_options(args, [args.controller], "simulate")
        return capsys.readouterr().err

    assert "--body-point applies to the VMC controllers only; ignored" in warnings(
        "--controller", "qp", "--body-point", "0.2"
    )
    assert "--solver applies to the QP and MPC controllers only; ignored" in warnings(
        "--controller", "vmc-ankle", "--solver", "proxqp"
    )
    assert warnings("--controller", "qp", "--solver", "proxqp") == ""
    assert warnings("--controller", "vmc-hip-ankle", "--body-point", "0.2") == ""
    # given with its default value, an option that does not apply is still named
    assert "--gains applies to the VMC controllers only" in warnings("--controller", "qp", "--gains", "table-7-2")
    assert "--solver applies to the QP and MPC" in warnings("--controller", "vmc-ankle", "--solver=daqp")
    assert warnings("--controller", "qp") == ""
