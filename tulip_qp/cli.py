"""Command line: ``tulip-qp SUBCOMMAND`` (also ``python -m tulip_qp``).

Subcommands: ``simulate`` (one push, saves its log), ``sweep`` (largest
allowable push per controller), ``info`` (what the URDF says), plus those
registered by other modules: ``simple-models``, ``view``, ``plot``. Every
subcommand has ``--help`` and ``--json``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import NoReturn

from tulip_qp.cli_options import add
from tulip_qp.controllers import CONTROLLERS, make_controller
from tulip_qp.controllers.gains import preset
from tulip_qp.model import ModelError, load_robot
from tulip_qp.push import MAX_IMPULSE, GaussianPush
from tulip_qp.qp.hardware_settings import DeclaredHardware, derive_settings
from tulip_qp.qp.settings import QpSettings
from tulip_qp.simulation import (
    ACTUATORS,
    CONTACT_MODELS,
    COP_LIMITS,
    SENSINGS,
    SimulationConfig,
    simulate,
)
from tulip_qp.sweep import DISTURBANCES, SweepJob, check_settings, format_table, run_sweep, write_csv, write_json
from tulip_qp.validation import check_number

#: Default largest scanned impulse by disturbance (N s): the rod's cables reach about 11.7 N s.
ROD_MAXIMUM = {"rod": 10.0}
#: Modules that add their own subcommands through ``register(subparsers)``.
PLUGINS = (
    "tulip_qp.simple_models.cli",
    "tulip_qp.viz.cli",
    "tulip_qp.experiment.cli",
    "tulip_qp.optimal.cli",
    "tulip_qp.atlas.cli",
    "tulip_qp.explain.cli",
    "tulip_qp.compare",
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, like every other error of the command line.

    Abbreviations are off: ``--controller`` must not quietly stand for ``--controllers``."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_known_args(self, args=None, namespace=None):
        """Parse as argparse does; ``given_options`` of the result names the options the command line
        gave, so that an option given with its default value can still be told it does not apply."""
        tokens = sys.argv[1:] if args is None else list(args)
        namespace, extras = super().parse_known_args(args, namespace)
        namespace.given_options = {str(token).split("=", 1)[0] for token in tokens if str(token).startswith("--")}
        return namespace, extras


def check_output(path: str | None, option: str, directory: bool = False) -> None:
    """Raise ``ValueError`` naming ``option`` if ``path`` cannot be written, before any work is done.

    Parameters
    ----------
    path
        The file (or with ``directory`` the folder) to be written; None or ``-`` (stdout) pass.
        Missing parent folders pass: the writers create them.
    option
        The command-line option that gave ``path``, for the message.
    directory
        ``path`` is a folder (it must not be an existing file) rather than a file (it must not be
        an existing folder).
    """
    if path is None or path == "-":
        return
    if not str(path).strip():  # '' would write nothing, or into the working directory
        raise ValueError(f"{option} is empty: give a {'folder' if directory else 'file'} name")
    target = Path(path)
    if directory and target.exists() and not target.is_dir():
        raise ValueError(f"{option} {path}: is a file, not a directory")
    if not directory and target.is_dir():
        raise ValueError(f"{option} {path}: is a directory, not a file")
    ancestor = next(parent for parent in target.absolute().parents if parent.exists())
    if not ancestor.is_dir():
        raise ValueError(f"{option} {path}: {ancestor} is a file, not a directory")
    if not os.access(ancestor, os.W_OK):
        raise ValueError(f"{option} {path}: {ancestor} is not writable")
    # what the checks above cannot foresee (a folder under /proc, a full or read-only disk): try it,
    # making the folder the writer would make anyway and a file in it, removed at once
    folder = target if directory else target.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise ValueError(f"{option} {path}: cannot write there ({error.strerror or error})") from None


def check_input_folder(path: str | None, option: str) -> None:
    """Raise ``ValueError`` naming ``option`` unless ``path`` is None or an existing folder to read."""
    if path is None:
        return
    if not str(path).strip():
        raise ValueError(f"{option} is empty: give a folder name")
    if not Path(path).is_dir():
        raise ValueError(f"{option} {path}: no such folder")


def _write_text(path: str, text: str, option: str = "--json") -> None:
    """Write ``text`` to ``path``, creating its folder (checked by :func:`check_output`); a failure is a
    ``ValueError`` naming ``option`` and the path (a place the check cannot foresee, e.g. under /proc)."""
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(text)
    except OSError as error:
        raise ValueError(f"{option} {path}: cannot be written ({error.strerror or error})") from error


def _finite(args: argparse.Namespace, name: str, minimum: float, maximum: float) -> float | None:
    """``args.<name>`` if it is None or in [``minimum``, ``maximum``], else ``ValueError`` naming the option.

    For the VMC's ``--body-point`` and ``--transition-time``, which the gains and the controller
    take unchecked.
    """
    value = getattr(args, name, None)
    if value is not None:
        check_number("", f"--{name.replace('_', '-')}", value, minimum, maximum)
    return value


def _controller_options(args: argparse.Namespace, controller: str) -> dict:
    """Constructor options for a controller from the parsed arguments."""
    # a transition longer than any run, a body point off any trunk (m above the hip): not a setting
    transition_time, body_point = _finite(args, "transition_time", 0.0, 10.0), _finite(args, "body_point", -2.0, 2.0)
    if controller.startswith("vmc"):
        options = {"gains": args.gains}
        if transition_time is not None:
            options["gains"] = preset(args.gains).with_(transition_time=transition_time)
        if body_point is not None:
            options["body_point"] = (0.0, 0.0, body_point)
        return options
    hardware = _declared(args) if hasattr(args, "actuator") else None
    return {"solver": args.solver} if hardware is None else {"solver": args.solver, "hardware": hardware}


def warn_unused_options(args: argparse.Namespace, controllers: list[str], command: str) -> None:
    """Say on standard error which given controller options no chosen controller takes (they are ignored)."""
    vmc = [name.startswith("vmc") for name in controllers]
    named = getattr(args, "given_options", set())
    unused = []
    if not any(vmc):
        given = [("--gains", args.gains != "table-7-2"), ("--body-point", args.body_point is not None)]
        given.append(("--transition-time", args.transition_time is not None))
        unused += [name for name, set_ in given if set_ or name in named]
    if all(vmc) and (args.solver != "daqp" or "--solver" in named):
        unused.append("--solver")
    for name in unused:
        kind = "VMC" if name != "--solver" else "QP and MPC"
        print(f"tulip-qp {command}: warning: {name} applies to the {kind} controllers only; ignored", file=sys.stderr)


def add_search_options(parser: argparse.ArgumentParser, command: str) -> None:
    """The largest-push search's options, the same in every subcommand that searches (:mod:`tulip_qp.search`)."""
    add(parser, command, "--step")
    add_cache_options(parser, command)


def add_cache_options(parser: argparse.ArgumentParser, command: str) -> None:
    """Where searches start from (``--cache``, ``--no-cache``) and how long their runs are (``--full-length``)."""
    add(parser, command, "--cache", "--no-cache", "--full-length")


def search_cache(args: argparse.Namespace) -> str | None:
    """The ``--cache`` folder, or None with ``--no-cache``; checked as an output folder."""
    if args.no_cache:
        return None
    check_output(args.cache, "--cache", directory=True)
    return args.cache


def _choice(parser: argparse.ArgumentParser, name: str, choices: tuple, default: str, meaning: str) -> None:
    """Add option ``name`` taking one of ``choices``; its help is ``meaning`` and the default."""
    parser.add_argument(name, default=default, choices=choices, help=f"{meaning} (default {default})")


def _hardware_options(parser: argparse.ArgumentParser) -> None:
    """``--actuator`` and ``--sensing``: what the simulated robot has, declared to the QP-based controllers."""
    _choice(parser, "--actuator", ACTUATORS, "ideal", "ideal: torque sources; sea: TULip's series-elastic actuators")
    _choice(
        parser, "--sensing", SENSINGS, "ideal", "ideal: the true state; thesis: encoders, filtered velocity, CoM drift"
    )


def _declared(args: argparse.Namespace) -> DeclaredHardware | None:
    """The hardware the options simulate, for the QP to derive its settings from (None: nothing declared)."""
    hardware = DeclaredHardware(args.actuator, args.sensing)
    return None if hardware == DeclaredHardware() else hardware


def _add_common(parser: argparse.ArgumentParser, command: str) -> None:
    add(parser, command, "--push-frame", "--push-model", "--sigma", "--direction", "--gains")
    parser.add_argument(
        "--body-point",
        type=float,
        default=None,
        help="VMC frame {B} height above the hip in m (default: trunk CoM from the URDF)",
    )
    parser.add_argument(
        "--transition-time", type=float, default=None, help="VMC lunge-to-lock transition in s (default 0.5)"
    )
    add(parser, command, "--solver")
    _choice(
        parser,
        "--cop-limit",
        COP_LIMITS,
        "true-fz",
        "true-fz: CoP limit with the true F_z; thesis-mg: eq. 7-2 with F_z = m g",
    )
    parser.add_argument(
        "--substeps", type=int, default=None, help="physics steps per 1 ms control step (default 1, free foot 4)"
    )
    add(parser, command, "--contact", "--engine")
    _choice(
        parser,
        "--contact-model",
        CONTACT_MODELS,
        "rigid",
        "Pinocchio free foot: rigid (time-stepping impulses) or compliant (spring-dampers)",
    )
    parser.add_argument("--friction", type=float, default=0.7, help="Coulomb friction coefficient (default 0.7)")
    _hardware_options(parser)
    add(parser, command, "--sensing-seed")
    _choice(
        parser,
        "--disturbance",
        DISTURBANCES,
        "gaussian",
        "gaussian: eq. 4-3 push; rod: the thesis's rod, sized by its eq. 8-6 impulse",
    )


#: The :class:`SimulationConfig` fields that ``simulate`` and ``sweep`` take as options of the same name.
CONFIG_OPTIONS = (
    "substeps",
    "cop_limit",
    "contact",
    "engine",
    "contact_model",
    "friction",
    "actuator",
    "sensing",
    "sensing_seed",
)


def _config(args: argparse.Namespace) -> SimulationConfig:
    return SimulationConfig(**{name: getattr(args, name) for name in CONFIG_OPTIONS})


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run one push and save its log."""
    # np.savez adds the suffix, and the check is on the file it writes ('' is refused before it)
    check_output(args.log, "--log")
    out = args.log if args.log is None or args.log.endswith(".npz") else f"{args.log}.npz"
    check_output(out, "--log")
    check_output(args.json, "--json")
    robot = load_robot(args.model)
    warn_unused_options(args, [args.controller], "simulate")
    controller = make_controller(args.controller, robot, **_controller_options(args, args.controller))
    if args.disturbance == "rod":
        from tulip_qp.hardware.rod import DisturbanceRod, RodParameters, distance_for_impulse

        if args.peak is not None:
            raise ValueError("--peak does not apply to the rod; size it with --impulse (eq. 8-6)")
        rod = RodParameters()
        push = DisturbanceRod(distance_for_impulse(args.impulse, rod), rod, frame=args.push_frame)
    elif args.impulse is not None:
        push = GaussianPush.from_impulse(
            args.impulse, sigma=args.sigma, direction=args.direction, frame=args.push_frame, model=args.push_model
        )
    else:
        push = GaussianPush(
            args.peak, sigma=args.sigma, direction=args.direction, frame=args.push_frame, model=args.push_model
        )
        if push.impulse > MAX_IMPULSE:
            raise ValueError(f"--peak {args.peak} N gives {push.impulse:g} N s, more than {MAX_IMPULSE:g} N s")
    log = simulate(robot, controller, push, _config(args))
    summary = log.summary()
    if args.log:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        summary["log"] = str(log.save(out))
    if args.json:
        text = json.dumps(summary, indent=2)
        if args.json == "-":
            print(text)
        else:
            _write_text(args.json, text)
    status = "recovered" if summary["recovered"] else "fell"
    print(
        f"{args.controller} on {args.model}, {push.impulse:.2f} N s at '{push.frame}' ({args.disturbance}): {status} "
        f"- {summary['reason']}"
    )
    print(
        f"  ankle-saturated steps {summary['ankle_saturated_steps']}, torque-saturated steps "
        f"{summary['torque_saturated_steps']}, solver fallbacks {summary['solver_failed_steps']}, "
        f"hip range {summary['hip_range_rad'][0]:.3f} .. {summary['hip_range_rad'][1]:.3f} rad"
    )
    if args.log:
        print(f"  log written to {summary['log']}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """Largest allowable impulse for each (model, controller)."""
    check_output(args.json, "--json")
    check_output(args.csv, "--csv")
    warn_unused_options(args, list(args.controllers), "sweep")
    check_settings(
        args.models, args.controllers, args.push_frame, lambda controller: _controller_options(args, controller)
    )
    maximum = args.max_impulse if args.max_impulse is not None else ROD_MAXIMUM.get(args.disturbance, 20.0)
    jobs = [
        SweepJob(
            model=model,
            controller=controller,
            push_frame=args.push_frame,
            push_model=args.push_model,
            sigma=args.sigma,
            direction=args.direction,
            controller_options=tuple(sorted(_controller_options(args, controller).items())),
            step=args.step,
            maximum=maximum,
            config=_config(args),
            disturbance=args.disturbance,
        )
        for model in args.models
        for controller in args.controllers
    ]
    results = run_sweep(
        jobs,
        workers=args.workers,
        show_progress=not args.quiet,
        cache=search_cache(args),
        full_length=args.full_length,
    )
    # with --json - the JSON is standard output, so the table goes to standard error
    print(format_table(results), file=sys.stderr if args.json == "-" else sys.stdout)
    if args.json:
        write_json(results, args.json)
    if args.csv:
        write_csv(results, args.csv)
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    """Print what the URDF gives: masses, limits, foot edges, CoM height, holding at the range limits."""
    from tulip_qp.holding import holding_sides
    from tulip_qp.posture import nominal_posture

    check_output(args.json, "--json")
    robot = load_robot(args.model)
    data = robot.data()
    import pinocchio as pin

    q0 = nominal_posture(robot)
    com = pin.centerOfMass(robot.model, data, q0)
    info = {
        "name": robot.name,
        "urdf": str(robot.path),
        "mass_kg": robot.mass_above_ankle,
        "joints": robot.joint_names,
        "lower_rad": robot.lower.tolist(),
        "upper_rad": robot.upper.tolist(),
        "effort_Nm": robot.effort_limit.tolist(),
        "velocity_rad_s": robot.velocity_limit.tolist(),
        "toe_x_m": robot.toe_x,
        "heel_x_m": robot.heel_x,
        "standing_com_m": [float(com[0]), float(com[2])],
        "standing_q_rad": q0.tolist(),
    }
    # can each joint hold the robot at its range limits within its effort (tulip_qp.holding)?
    holding = holding_sides(robot)
    hardware = _declared(args) or DeclaredHardware()
    _, derived = derive_settings(robot, QpSettings(), hardware)
    qp = [{"setting": d.name, "value": d.value, "reason": d.reason} for d in derived]
    if args.json:
        text = json.dumps({**info, "holding": [side.to_dict() for side in holding], "qp_derived": qp}, indent=2)
        if args.json == "-":
            print(text)
        else:
            _write_text(args.json, text)
    if args.json != "-":
        for key, value in info.items():
            print(f"{key:>16}: {value}")
        print(f"{'holding':>16}: gravity at the range limits against the effort (tulip_qp.holding)")
        for side in holding:
            print(f"{'':>18}{side.describe()}")
        declared = f"--actuator {hardware.actuator} --sensing {hardware.sensing}"
        print(f"{'qp settings':>16}: derived from {declared} (tulip_qp.qp.hardware_settings)")
        for item in qp or [{"setting": "none", "value": "-", "reason": "the defaults hold"}]:
            value = f"{item['value']:.3g}" if isinstance(item["value"], float) else item["value"]
            print(f"{'':>18}{item['setting']} = {value}: {item['reason']}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = _Parser(prog="tulip-qp", description=__doc__.split("\n")[0])
    subparsers = parser.add_subparsers(dest="command", required=True)

    simulate_parser = subparsers.add_parser("simulate", help="simulate one push and save its log")
    add(simulate_parser, "simulate", "--model")
    _add_common(simulate_parser, "simulate")
    simulate_parser.add_argument(
        "--controller", default="vmc-hip-ankle", choices=CONTROLLERS, help="(default: vmc-hip-ankle)"
    )
    size = simulate_parser.add_mutually_exclusive_group()
    size.add_argument("--impulse", type=float, default=None, help="push impulse in N s (default 5)")
    size.add_argument("--peak", type=float, default=None, help="push peak force in N")
    simulate_parser.add_argument("--log", default=None, help="write the run log to this .npz file")
    add(simulate_parser, "simulate", "--json", json="write the run summary as JSON (- for standard output)")
    simulate_parser.set_defaults(func=cmd_simulate)

    sweep_parser = subparsers.add_parser("sweep", help="largest allowable push per controller")
    add(sweep_parser, "sweep", "--models", "--controllers")
    _add_common(sweep_parser, "sweep")
    add_search_options(sweep_parser, "sweep")
    add(sweep_parser, "sweep", "--max-impulse", "--workers", "--json")
    sweep_parser.add_argument("--csv", default=None, help="write results as CSV")
    add(sweep_parser, "sweep", "--quiet")
    sweep_parser.set_defaults(func=cmd_sweep)

    info_parser = subparsers.add_parser(
        "info", help="what the URDF gives (masses, limits, foot), and the QP's settings for the declared hardware"
    )
    add(info_parser, "info", "--model", "--json")
    _hardware_options(info_parser)
    info_parser.set_defaults(func=cmd_info)

    for name in PLUGINS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as error:
            if error.name != name:
                raise
            continue
        if hasattr(module, "register"):
            module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; bad input ends with a one-line error and exit code 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "simulate" and args.impulse is None and args.peak is None:
        args.impulse = 5.0
    try:
        return int(args.func(args) or 0)
    except (ModelError, ValueError, OSError, ImportError) as error:
        print(f"tulip-qp {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["build_parser", "check_input_folder", "check_output", "main"]
