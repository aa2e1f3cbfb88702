"""Bad input is refused where it enters: one clear line naming the option and its value, exit code 2.

Every option of every subcommand (``simulate``, ``sweep``, ``info`` and the plugins' ``simple-models``,
``view``, ``plot``, ``experiment``) gets a bad value here. The searches behind ``sweep`` and
``experiment`` would run for minutes, or for ever (a zero step), if a value got through: each case
must be refused within seconds.
"""

import signal

import pytest

from tulip_qp.cli import main


class HangError(Exception):
    """Bad input was not refused in time (not an OSError, which the command line would report)."""


@pytest.fixture(autouse=True)
def refused_at_once():
    def expire(signum, frame):
        raise HangError("bad input was not refused within 20 s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    """A plain file and a folder to aim outputs at."""
    root = tmp_path_factory.mktemp("outputs")
    (root / "file").write_text("")
    return {"FILE": str(root / "file"), "DIR": str(root), "UNDER_FILE": str(root / "file" / "out.json")}


SIM = ["simulate", "--model", "dipm", "--controller", "vmc-ankle"]
SWEEP = ["sweep", "--models", "dipm", "--controllers", "vmc-ankle", "--quiet", "--workers", "1"]

# (argv, words the one-line message must contain: the option's name and the bad value)
CASES = {
    # options shared by simulate and sweep
    "simulate --model": (["simulate", "--model", "nowhere.urdf"], ["nowhere.urdf"]),
    "simulate --push-frame": ([*SIM, "--push-frame", "nose"], ["push frame", "'nose'"]),
    "simulate --push-model": ([*SIM, "--push-model", "wind"], ["--push-model", "'wind'"]),
    "simulate --sigma 0": ([*SIM, "--sigma", "0"], ["sigma", "0.0"]),
    "simulate --sigma nan": ([*SIM, "--sigma", "nan"], ["sigma", "nan"]),
    "simulate --sigma nan --peak": ([*SIM, "--peak", "10", "--sigma", "nan"], ["sigma", "nan"]),
    "simulate --sigma text": ([*SIM, "--sigma", "wide"], ["--sigma", "'wide'"]),
    "simulate --direction": ([*SIM, "--direction", "2"], ["--direction", "'2'"]),
    "simulate --gains": ([*SIM, "--gains", "table-1"], ["--gains", "'table-1'"]),
    "simulate --body-point": ([*SIM, "--body-point", "nan"], ["--body-point", "nan"]),
    "simulate --transition-time": ([*SIM, "--transition-time", "-1"], ["--transition-time", "-1.0"]),
    "simulate --solver": ([*SIM[:-1], "qp", "--solver", "nosuch"], ["'nosuch'"]),
    "simulate --cop-limit": ([*SIM, "--cop-limit", "mg"], ["--cop-limit", "'mg'"]),
    "simulate --substeps 0": ([*SIM, "--substeps", "0"], ["substeps", "0"]),
    "simulate --substeps 1.5": ([*SIM, "--substeps", "1.5"], ["--substeps", "'1.5'"]),
    # finite but absurd: refused before the work, which would allocate or run for hours
    "simulate --sigma 1e9": ([*SIM, "--sigma", "1e9"], ["sigma", "1000000000.0"]),
    "simulate --substeps 1e7": ([*SIM, "--substeps", "10000000"], ["substeps", "10000000"]),
    "sweep --step 1e-6": ([*SWEEP, "--step", "1e-6"], ["step", "1e-06"]),
    "simulate --contact": ([*SIM, "--contact", "ice"], ["--contact", "'ice'"]),
    "simulate --engine": ([*SIM, "--engine", "bullet"], ["--engine", "'bullet'"]),
    "simulate --contact-model": ([*SIM, "--contact-model", "soft"], ["--contact-model", "'soft'"]),
    "simulate --friction 0": ([*SIM, "--friction", "0"], ["friction", "0.0"]),
    "simulate --friction nan": ([*SIM, "--friction", "nan"], ["friction", "nan"]),
    "simulate --actuator": ([*SIM, "--actuator", "hydraulic"], ["--actuator", "'hydraulic'"]),
    "simulate --sensing": ([*SIM, "--sensing", "camera"], ["--sensing", "'camera'"]),
    "simulate --sensing-seed": ([*SIM, "--sensing-seed", "-1"], ["sensing_seed", "-1"]),
    "simulate --disturbance": ([*SIM, "--disturbance", "ball"], ["--disturbance", "'ball'"]),
    # simulate only
    "simulate --controller": ([*SIM[:-1], "pid"], ["--controller", "'pid'"]),
    "simulate --impulse nan": ([*SIM, "--impulse", "nan"], ["impulse", "nan"]),
    "simulate --impulse inf": ([*SIM, "--impulse", "inf"], ["impulse", "inf"]),
    "simulate --impulse -1": ([*SIM, "--impulse", "-1"], ["impulse", "-1.0"]),
    "simulate --peak": ([*SIM, "--peak", "-5"], ["peak", "-5.0"]),
    "simulate --impulse --peak": ([*SIM, "--impulse", "1", "--peak", "5"], ["--peak", "--impulse"]),
    "simulate rod --impulse": ([*SIM, "--disturbance", "rod", "--impulse", "30"], ["rod impulse", "30.0"]),
    "simulate --log": ([*SIM, "--log", "UNDER_FILE"], ["--log", "UNDER_FILE"]),
    "simulate --json": ([*SIM, "--json", "DIR"], ["--json", "DIR"]),
    # sweep
    "sweep --models": (["sweep", "--models", "dipm", "nowhere.urdf"], ["nowhere.urdf"]),
    "sweep --push-frame": ([*SWEEP, "--push-frame", "nose"], ["push frame", "'nose'"]),
    "sweep --sigma": ([*SWEEP, "--sigma", "0"], ["sigma", "0.0"]),
    "sweep --friction": ([*SWEEP, "--friction", "-1"], ["friction", "-1.0"]),
    "sweep --substeps": ([*SWEEP, "--substeps", "0"], ["substeps", "0"]),
    "sweep --controllers": (["sweep", "--controllers", "vmc-ankle", "pid"], ["--controllers", "'pid'"]),
    "sweep --step 0": ([*SWEEP, "--step", "0"], ["step", "0.0"]),
    "sweep --step nan": ([*SWEEP, "--step", "nan"], ["step", "nan"]),
    "sweep --step -1": ([*SWEEP, "--step", "-1"], ["step", "-1.0"]),
    "sweep --max-impulse nan": ([*SWEEP, "--max-impulse", "nan"], ["max impulse", "nan"]),
    "sweep --max-impulse inf": ([*SWEEP, "--max-impulse", "inf"], ["max impulse", "inf"]),
    "sweep --max-impulse 0": ([*SWEEP, "--max-impulse", "0"], ["max impulse", "0.0"]),
    "sweep --max-impulse < step": ([*SWEEP, "--max-impulse", "0.1"], ["max impulse 0.1", "step 0.16"]),
    "sweep rod --max-impulse": ([*SWEEP, "--disturbance", "rod", "--max-impulse", "30"], ["max impulse 30.0"]),
    "sweep --workers": ([*SWEEP[:-1], "0"], ["workers", "0"]),
    "sweep --json": ([*SWEEP, "--json", "DIR"], ["--json", "DIR"]),
    "sweep --csv": ([*SWEEP, "--csv", "UNDER_FILE"], ["--csv", "UNDER_FILE"]),
    # info
    "info --model": (["info", "--model", "nowhere.urdf"], ["nowhere.urdf"]),
    "info --json where nothing can be written": (["info", "--json", "/proc/tulip_qp.json"], ["--json", "/proc/"]),
    "explain --out a file": (["explain", "--out", "FILE"], ["--out", "FILE"]),
    "compare --out a file": (["compare", "--out", "FILE"], ["--out", "FILE"]),
    # simple-models
    "simple-models --model": (["simple-models", "--model", "nowhere.urdf"], ["nowhere.urdf"]),
    "simple-models --sigma 0": (["simple-models", "--sigma", "0"], ["sigma", "0.0"]),
    "simple-models --sigma nan": (["simple-models", "--sigma", "nan"], ["sigma", "nan"]),
    "simple-models --out": (["simple-models", "--out", "FILE"], ["--out", "FILE"]),
    "simple-models --json": (["simple-models", "--json", "DIR"], ["--json", "DIR"]),
    # view and plot (the options are checked before the logs are read)
    "view runs": (["view", "missing.npz"], ["missing.npz"]),
    "view an empty file": (["view", "FILE"], ["FILE", "not a tulip_qp run log"]),
    "plot with nothing to plot": (["plot", "--out", "DIR"], ["nothing to plot"]),
    "atlas --bound-dir missing": (
        ["atlas", "--out", "DIR", "--bound-dir", "no_such_bounds"],
        ["--bound-dir", "no_such_bounds"],
    ),
    # empty output paths wrote nothing, or into the working directory
    "simulate --log ''": ([*SIM, "--log", ""], ["--log is empty"]),
    "bound --json ''": (["bound", "--model", "dipm", "--json", ""], ["--json is empty"]),
    "bound --json under a file": (["bound", "--model", "dipm", "--json", "UNDER_FILE"], ["--json", "UNDER_FILE"]),
    "bound --bound-dir a file": (["bound", "--model", "dipm", "--bound-dir", "FILE"], ["--bound-dir", "FILE"]),
    "simple-models --out ''": (["simple-models", "--out", ""], ["--out is empty"]),
    "bound --grid-ms 1e-9": (["bound", "--model", "dipm", "--grid-ms", "1e-9"], ["--grid-ms", "1e-09"]),
    "bound --horizon 1e9": (["bound", "--model", "dipm", "--horizon", "1e9"], ["--horizon", "1e+09"]),
    "view --port 0": (["view", "missing.npz", "--port", "0"], ["--port", "0"]),
    "view --port 70000": (["view", "missing.npz", "--port", "70000"], ["--port", "70000"]),
    "view --fps": (["view", "missing.npz", "--fps", "0"], ["fps", "0.0"]),
    "view --fps 1e9": (["view", "missing.npz", "--fps", "1e9"], ["fps", "1000000000.0"]),
    "view --duration 1e9": (["view", "missing.npz", "--duration", "1e9"], ["duration", "1000000000.0"]),
    "view --speed": (["view", "missing.npz", "--speed", "nan"], ["speed", "nan"]),
    "view --duration": (["view", "missing.npz", "--duration", "-2"], ["duration", "-2.0"]),
    "view --fall-time": (["view", "missing.npz", "--fall-time", "-1"], ["fall_time", "-1.0"]),
    "view --html": (["view", "missing.npz", "--html", "DIR"], ["--html", "DIR"]),
    "view --json": (["view", "missing.npz", "--json", "UNDER_FILE"], ["--json", "UNDER_FILE"]),
    "plot runs": (["plot", "missing.npz", "--out", "DIR"], ["missing.npz"]),
    "plot --out": (["plot", "--out", "FILE"], ["--out", "FILE"]),
    "plot --results": (["plot", "--out", "DIR", "--results", "missing.json"], ["--results", "missing.json"]),
    "plot --json": (["plot", "--out", "DIR", "--json", "DIR"], ["--json", "DIR"]),
    # experiment
    "experiment --model": (["experiment", "--model", "nowhere.urdf"], ["nowhere.urdf"]),
    "experiment --engines": (["experiment", "--engines", "bullet"], ["--engines", "'bullet'"]),
    "experiment --tables": (["experiment", "--tables", "table-9"], ["--tables", "'table-9'"]),
    "experiment --sensing-seed": (["experiment", "--sensing-seed", "-1"], ["sensing_seed", "-1"]),
    "experiment --workers": (["experiment", "--workers", "0"], ["workers", "0"]),
    "experiment --json": (["experiment", "--json", "DIR"], ["--json", "DIR"]),
    "experiment --out": (["experiment", "--out", "FILE"], ["--out", "FILE"]),
}


def run(argv: list[str], capsys) -> tuple[int, str]:
    """Exit code and stderr of ``tulip-qp argv`` run in this process (argparse's errors exit)."""
    try:
        code = main(argv)
    except SystemExit as exit_info:
        code = exit_info.code
    return code, capsys.readouterr().err


@pytest.mark.parametrize("argv, words", list(CASES.values()), ids=list(CASES))
def test_bad_option_is_one_clear_line(argv, words, paths, capsys):
    argv = [paths.get(arg, arg) for arg in argv]
    code, err = run(argv, capsys)
    assert code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert f"tulip-qp {argv[0]}: error: " in err
    for word in words:
        assert paths.get(word, word) in err, err


def test_entry_point_refuses_a_zero_step_at_once(capsys):
    """The command: a zero scan step used to loop for ever, a zero sigma to end in a traceback.

    Run through ``main`` in this process (what ``python -m tulip_qp`` calls; ``test_cli`` runs that entry
    point for real), under this module's 20 s alarm: the whole of stderr, and exit code 2."""
    for argv, message in (
        (["sweep", "--step", "0"], "tulip-qp sweep: error: sweep step must be a finite number > 0 N s, got 0.0\n"),
        (
            ["simulate", "--sigma", "0"],
            "tulip-qp simulate: error: push sigma must be a finite number in (0, 1] s (a push, not a lean), got 0.0\n",
        ),
    ):
        code, err = run(argv, capsys)
        assert code == 2 and err == message


def test_main_job_refuses_a_bad_search_option_in_one_line(monkeypatch, tmp_path, capsys):
    """The main job checks its search options before any search starts: one line, exit code 2.

    The script runs as ``__main__`` in this process (``runpy``), not in a new interpreter: the same
    ``if __name__ == "__main__"`` block, without the 3-4 s of importing the package again.
    """
    import runpy
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "examples" / "compare_vmc_qp.py"
    monkeypatch.chdir(tmp_path)  # the script makes its output folder (compare_output) before the check
    monkeypatch.setattr("sys.argv", [str(script), "--step", "nan"])
    with pytest.raises(SystemExit) as exit_info:
        runpy.run_path(str(script), run_name="__main__")
    assert exit_info.value.code == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "tulip-qp compare: error: sweep step must be a finite number > 0 N s, got nan"
    ]


# --- every option of every subcommand, generated from the parsers ----------------------------------

#: The least arguments each subcommand needs (RUN: a short run log; OUT: a fresh folder).
BASES = {
    "simulate": SIM,
    "sweep": SWEEP,
    "info": ["info"],
    "simple-models": ["simple-models"],
    "view": ["view", "RUN", "--html", "OUT/view.html"],
    "plot": ["plot", "RUN", "--out", "OUT"],
    "experiment": ["experiment", "--quiet"],
    "bound": ["bound", "--model", "dipm", "--quiet"],
    "atlas": ["atlas", "--quiet", "--out", "OUT"],
    "explain": ["explain"],
    "compare": ["compare"],
}
#: Options that name a file or folder to write.
OUTPUTS = {"--json", "--out", "--csv", "--log", "--html", "--filmstrip", "--screenshot", "--figures", "--cache"}
#: An output under /proc: the folder checks pass (root may write /proc), only trying it fails.
UNWRITABLE = "/proc/tulip_qp/out"


def _generated_cases() -> list[tuple[str, str, str]]:
    """(subcommand, option, bad value) for every option that takes a value: numbers get nan, inf, an
    absurdly negative and an absurdly large one; text gets ''; outputs also an unwritable path."""
    import argparse

    from tulip_qp.cli import build_parser

    subparsers = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    cases = []
    for command, parser in subparsers.choices.items():
        for action in parser._actions:
            if not action.option_strings or action.nargs == 0 or action.choices or action.dest == "help":
                continue
            option = action.option_strings[0]
            if action.type in (float, int):
                values = ["nan", "inf", "-1e9", "1e12"]
            else:
                values = [""] + ([UNWRITABLE] if option in OUTPUTS else [])
            cases += [(command, option, value) for value in values]
    return cases


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    """A 0.1 s run's log, for the subcommands that read one."""
    path = tmp_path_factory.mktemp("run") / "run.npz"
    assert main([*SIM, "--impulse", "1", "--log", str(path)]) == 0
    return str(path)


@pytest.mark.parametrize(("command", "option", "value"), _generated_cases())
def test_every_option_refuses_a_bad_value_in_one_line(command, option, value, run_log, tmp_path, capsys):
    """nan, inf, -1e9, 1e12, '' and an unwritable path, for every option of every subcommand: exit code 2,
    one line naming the option, before any work (this module's alarm)."""
    argv = [arg.replace("RUN", run_log).replace("OUT", str(tmp_path)) for arg in BASES[command]]
    argv += [option, value]
    if option == "--solver" and command in ("simulate", "sweep"):  # a QP backend means something to the QP only
        argv += ["--controller", "qp"] if command == "simulate" else ["--controllers", "qp"]
    capsys.readouterr()
    code, err = run(argv, capsys)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"tulip-qp {command}: error: "), err
    key = option[2:]
    names = {key, key.replace("-", " "), key.replace("-", "_"), key.rstrip("s")}
    assert any(name in lines[0] for name in names), err
