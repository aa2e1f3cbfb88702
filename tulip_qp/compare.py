"""Main job: how hard can TULip be pushed, with the thesis's VMC and with the QP controller?

With no arguments, on ``dipm.urdf`` and ``tulip.urdf``:

1. finds the largest allowable impulse of ``vmc-ankle``, ``vmc-hip-ankle``,
   ``qp-ankle``, ``qp``, ``mpc-ankle`` and ``mpc`` (push at the URDF's ``push`` frame: the trunk CoM
   of the DIPM, 0.365 m above the hip on TULip; Gaussian, sigma = 0.08/6 s)
   on the fixed foot and on a free foot (``contact="foot"``), each in
   Pinocchio and, where ``mujoco`` is installed (``pip install -e '.[mujoco]'``),
   in MuJoCo;
2. prints the limits side by side with the thesis's numbers (Table 7-3), and
   the simulator's constraint counts with the foot's largest pitch and
   heel/toe lift in recovered runs;
3. prints each controller's fixed-foot limit as a percentage of the physical limit of its hip
   mode (``tulip-qp bound``, read from ``results/bounds``; hip-locked controllers against the
   hip-locked bound);
4. re-runs, on the first model with the free foot, one push that the best
   VMC fails (its foot tips over) and the QP survives, for every controller,
   and writes into the output folder the run logs, the thesis-style plots, a
   self-contained meshcat HTML playback and a filmstrip of its key frames;
5. plays ``qp`` and ``mpc`` side by side (``playback_qp_mpc.html``) on a push between their limits,
   one that only ``mpc`` survives, where there is one.

``tulip-qp compare`` runs it (``python examples/compare_vmc_qp.py`` is the same command, the README's
first); ``tulip-qp compare --help`` lists the options.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import asdict
from pathlib import Path

from tulip_qp.cli import add_search_options, search_cache
from tulip_qp.cli_options import add, subcommand
from tulip_qp.controllers import CONTROLLERS, make_controller
from tulip_qp.model import load_robot
from tulip_qp.optimal.cache import hip_mode
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, simulate
from tulip_qp.sweep import SweepJob, check_settings, format_table, run_sweep, write_json

#: (contact, engine) columns of the table.
SETTINGS = (("fixed", "pinocchio"), ("fixed", "mujoco"), ("foot", "pinocchio"), ("foot", "mujoco"))


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``compare`` subcommand (the main job) to an argparse subparsers object."""
    parser = subcommand(
        subparsers,
        cmd_compare,
        "the main job: every controller's largest push on both robots, fixed and free foot, both engines",
        __doc__.split("\n")[0],
    )
    add(parser, "compare", "--models", "--controllers", "--solver", "--push-frame", "--push-model", "--sigma")
    parser.add_argument(
        "--impulse",
        type=float,
        default=None,
        help="impulse of the played-back push (default: between the VMC's and the QP's limits)",
    )
    add_search_options(parser, "compare")
    add(parser, "compare", "--out", "--json", "--workers", out="output folder (default: compare_output)")
    parser.add_argument("--no-playback", action="store_true", help="skip the playback runs, plots and HTML")
    add(parser, "compare", "--engines", "--contacts")
    return parser


def mujoco_installed() -> bool:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def side_by_side(results, settings) -> str:
    """Limits (N s) per model and controller, one column per (contact, engine)."""
    limits = {(r.model, r.controller, r.contact, r.engine): r.max_impulse_Ns for r in results}
    rows = sorted({(r.model, r.controller) for r in results}, key=lambda key: (key[0], CONTROLLERS.index(key[1])))
    header = f"{'model':<8} {'controller':<15}" + "".join(f" {c + ' / ' + e:>18}" for c, e in settings)
    lines = [header]
    for model, controller in rows:
        cells = "".join(f" {limits.get((model, controller, c, e), float('nan')):>18.2f}" for c, e in settings)
        lines.append(f"{model:<8} {controller:<15}" + cells)
    return "\n".join(lines)


def checks_table(results) -> str:
    """The simulator's own counts per search, over its recovered runs (and fallbacks over all its runs).

    CoP sat.: steps where the fixed foot had to saturate the ankle (the CoP left the foot); CoP>edge:
    how far (mm) the fixed foot's CoP passed a sole edge by the end of a step, the torques held
    (``RunLog.cop_excess``), the largest over the recovered runs; torque>:
    commands beyond the URDF effort; slip: steps with the ground force on its friction cone; fallbacks:
    failed QP solves; with a free foot the largest pitch and heel/toe lift, and the runs where an
    edge rose more than 0.1 mm (tipped).
    """
    header = (
        f"{'model':<8} {'controller':<15} {'contact':<7} {'engine':<9} {'runs':>7} {'CoP sat.':>8} {'CoP>edge':>8}"
        f" {'torque>':>8}"
        f" {'slip':>5} {'min F_z':>8} {'fallbacks':>9} {'(all runs)':>10} {'pitch':>9} {'lift':>8} {'tipped':>6}"
    )
    lines = [header]
    for r in results:
        c = r.checks
        pitch = c.get("max_foot_pitch_recovered_rad")
        foot = (
            f" {pitch * 1e3:>6.2f} mr {c['max_sole_lift_recovered_m'] * 1e3:>5.2f} mm {c['tipped_recovered_runs']:>6}"
            if pitch is not None
            else ""
        )
        lines.append(
            f"{r.model:<8} {r.controller:<15} {r.contact:<7} {r.engine:<9}"
            f" {str(c.get('recovered_runs', 0)) + '/' + str(r.runs):>7}"
            f" {c.get('ankle_saturated_steps_recovered', 0):>8}"
            f" {c.get('max_cop_excess_recovered_m', 0.0) * 1e3:>5.2f} mm"
            f" {c.get('torque_saturated_steps_recovered', 0):>8}"
            f" {c.get('slipping_steps_recovered', 0):>5} {c.get('min_normal_force_recovered_N', float('nan')):>8.1f}"
            f" {c.get('solver_failed_steps_recovered', 0):>9} {c.get('solver_failed_steps', 0):>10}" + foot
        )
    return "\n".join(lines)


def plans_table(results) -> str:
    """Failed plans of the planning controllers (``mpc``, ``mpc-ankle``): in recovered runs, all runs, of all."""
    header = f"{'model':<8} {'controller':<15} {'contact':<7} {'engine':<9} {'failed':>7} {'(all runs)':>10}"
    lines = [header + f" {'plans':>7}"]
    for r in results:
        c = r.checks
        if "plans" in c:
            lines.append(
                f"{r.model:<8} {r.controller:<15} {r.contact:<7} {r.engine:<9}"
                f" {c['plan_failures_recovered']:>7} {c['plan_failures']:>10} {c['plans']:>7}"
            )
    return "\n".join(lines) if len(lines) > 1 else ""


def stored_bounds(models, push_frame: str, sigma: float) -> dict:
    """Each model's cached hip-free and hip-locked bounds (``tulip-qp bound``); a model without is left out."""
    from tulip_qp.optimal.cache import BoundNotCachedError, limit_bounds

    bounds = {}
    for model in models:
        try:
            bounds[model] = limit_bounds(model, push_frame=push_frame, sigma=sigma)
        except BoundNotCachedError as missing:
            print(f"no physical limit for {model}: {missing}")
    return bounds


def limit_table(results, bounds: dict) -> str:
    """Fixed-foot Pinocchio limits beside the physical limit of the same hip mode, as a percentage, and
    beside that limit re-solved with the torques freed only when the push is seen (``reaction`` in the
    stored bound, ``examples/reaction_bound.py``; ``-`` where it was not computed)."""
    from tulip_qp.optimal.cache import hip_mode, percent_of_limit

    header = f"{'model':<8} {'controller':<15} {'limit':>7} {'hip':>7} {'bound':>7} {'certified':>9} {'% of bound':>10}"
    lines = [header + f" {'freed at':>9} {'% of it':>8}"]
    for r in results:
        if r.contact != "fixed" or r.engine != "pinocchio" or r.model not in bounds:
            continue
        record = bounds[r.model][hip_mode(r.controller)]
        reaction = record.get("reaction")
        later = (
            f" {reaction['force_N']:>7.0f} N {100.0 * r.max_impulse_Ns / reaction['bound_Ns']:>7.1f}%"
            if reaction
            else f" {'-':>9} {'-':>8}"
        )
        lines.append(
            f"{r.model:<8} {r.controller:<15} {r.max_impulse_Ns:>7.2f} {hip_mode(r.controller):>7}"
            f" {record['bound_Ns']:>7.2f} {record['certified_Ns'] or float('nan'):>9.2f}"
            f" {percent_of_limit(r.controller, r.max_impulse_Ns, bounds[r.model]):>9.1f}%" + later
        )
    return "\n".join(lines)


def controller_options(name: str, solver: str) -> tuple:
    return (("solver", solver),) if name.startswith(("qp", "mpc")) else ()


def playback_run(model: str, controller: str, impulse: float, args: argparse.Namespace, contact: str):
    """One full-length playback run (a worker-process task)."""
    robot = load_robot(model)
    push = GaussianPush.from_impulse(impulse, sigma=args.sigma, frame=args.push_frame, model=args.push_model)
    policy = make_controller(controller, robot, **dict(controller_options(controller, args.solver)))
    return simulate(robot, policy, push, SimulationConfig(contact=contact))


def qp_mpc_impulse(results, model: str, contact: str) -> float | None:
    """A push between ``qp``'s and ``mpc``'s limits (only ``mpc`` survives it), None if mpc does not beat qp."""
    played = [r for r in results if r.model == model and r.contact == contact and r.engine == "pinocchio"]
    limits = {r.controller: r.max_impulse_Ns for r in played or [r for r in results if r.model == model]}
    if not {"qp", "mpc"} <= set(limits) or limits["mpc"] <= limits["qp"] + 0.02:
        return None
    return round(0.5 * (limits["qp"] + limits["mpc"]), 2)


def playback_impulse(results, model: str) -> tuple[float, str]:
    """A push between the best VMC's limit and the QP's limit on ``model``, if there is one."""
    limits = {r.controller: r.max_impulse_Ns for r in results if r.model == model}
    vmc = max((limits[c] for c in limits if c.startswith("vmc")), default=None)
    qp = limits.get("qp")
    if vmc is None or qp is None:
        return 1.05 * max(limits.values()), "5 % above the largest limit found"
    if qp > vmc + 0.02:
        return round(0.5 * (vmc + qp), 2), f"between the best VMC limit ({vmc:.2f}) and the QP limit ({qp:.2f})"
    return round(vmc + 0.05, 2), f"no push separates them: the QP ({qp:.2f}) does not beat the VMC ({vmc:.2f})"


def playback(played, bars, args: argparse.Namespace, out: Path, contact: str) -> list[str]:
    """The playback runs, plots, HTML and filmstrip (item 4 and 5 of the module docstring); returns
    what to print.

    ``played``: the search results of the playback's contact mode in Pinocchio (they choose the
    pushes); ``bars``: the rows of the limit bar chart. Runs in a thread of its own while the
    remaining searches go on, its runs in processes of their own.
    """
    from tulip_qp.viz.chromium import ChromiumError
    from tulip_qp.viz.filmstrip import write_filmstrip
    from tulip_qp.viz.meshcat_export import write_html
    from tulip_qp.viz.plots import plot_largest_impulse, plot_runs

    lines = []
    model = args.models[0]
    impulse, why = (args.impulse, "given") if args.impulse is not None else playback_impulse(played, model)
    pair = qp_mpc_impulse(played, model, contact)
    runs = [(controller, impulse) for controller in args.controllers]
    runs += [(controller, pair) for controller in ("qp", "mpc")] if pair is not None else []
    # the playback runs are full length and independent: one process each, as the searches
    with ProcessPoolExecutor(max_workers=args.workers or os.cpu_count() or 1) as pool:
        futures = [pool.submit(playback_run, model, name, value, args, contact) for name, value in runs]
        played_logs = [future.result() for future in futures]
    logs = played_logs[: len(args.controllers)]
    for controller, log in zip(args.controllers, logs, strict=True):
        path = log.save(out / f"run_{model}_{controller}_{impulse:.2f}Ns.npz")
        outcome = "recovered" if log.outcome.recovered else "fell"
        lines.append(f"  {controller:<14} {impulse:.2f} N s: {outcome} ({log.outcome.reason}) -> {path}")
    where = "free foot" if contact == "foot" else "fixed foot"
    lines.append(f"playback push {impulse:.2f} N s on {model} ({where}, Pinocchio): {why}")
    figures = plot_runs(logs, out) + plot_largest_impulse(bars, out)
    html = out / "playback.html"
    write_html(logs, html)
    lines.append(
        f"wrote {len(figures)} figure files and {html} ({html.stat().st_size / 1e6:.1f} MB); "
        f"open it in a browser, or: tulip-qp view {out}/run_*.npz --serve"
    )
    try:
        strip = write_filmstrip(logs, out / "filmstrip.png")
        lines.append(f"wrote {strip['filmstrip']} ({strip['panels'][0]} runs x {strip['panels'][1]} key frames)")
    except ChromiumError as error:
        lines.append(f"no filmstrip ({error})")
    if pair is None:
        lines.append("no qp/mpc playback: mpc does not beat qp by more than the search's tolerance here")
    else:
        for controller, log in zip(("qp", "mpc"), played_logs[len(args.controllers) :], strict=True):
            lines.append(f"  {controller:<14} {pair:.2f} N s: {'recovered' if log.outcome.recovered else 'fell'}")
        write_html(played_logs[len(args.controllers) :], out / "playback_qp_mpc.html")
        lines.append(f"wrote {out / 'playback_qp_mpc.html'}: qp and mpc side by side at {pair:.2f} N s")
    return lines


def cmd_compare(args: argparse.Namespace) -> int:
    """Run the main job (module docstring) with the parsed options."""
    from tulip_qp.cli import check_output

    check_output(args.out, "--out", directory=True)
    check_output(args.json, "--json")
    if args.impulse is not None:  # the playback's push, checked before the searches that precede it
        GaussianPush.from_impulse(args.impulse, sigma=args.sigma)
    check_settings(args.models, args.controllers, args.push_frame, lambda c: dict(controller_options(c, args.solver)))
    start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    settings = [(c, e) for c, e in SETTINGS if c in args.contacts and e in args.engines]
    if "mujoco" in args.engines and not mujoco_installed():
        print("mujoco is not installed (pip install -e '.[mujoco]'): the MuJoCo columns are left out")
        settings = [(c, e) for c, e in settings if e != "mujoco"]
    jobs = [
        SweepJob(
            model,
            controller,
            push_frame=args.push_frame,
            push_model=args.push_model,
            sigma=args.sigma,
            controller_options=controller_options(controller, args.solver),
            step=args.step,
            config=SimulationConfig(contact=contact, engine=engine),
        )
        for contact, engine in settings
        for model in args.models
        for controller in args.controllers
    ]
    bounds = stored_bounds(args.models, args.push_frame, args.sigma)
    # the playback's pushes come from its contact mode in Pinocchio, the bar chart from the fixed foot
    contact = "foot" if "foot" in args.contacts else "fixed"
    needed = {(contact, "pinocchio"), ("fixed", "pinocchio")} & set(settings)
    done: dict = {}
    printed: set = set()
    threads = ThreadPoolExecutor(max_workers=1)
    playing = []

    def start_playback(results) -> None:
        played = [r for r in results if r.contact == contact and r.engine == "pinocchio"] or results
        bars = [
            {**asdict(r), "bound_Ns": bounds.get(r.model, {}).get(hip_mode(r.controller), {}).get("bound_Ns")}
            for r in results
            if r.contact == "fixed" and r.engine == "pinocchio"
        ]
        playing.append(threads.submit(playback, played, bars or [asdict(r) for r in results], args, out, contact))

    def print_setting(index: int, result) -> None:
        """Print a (contact, engine) column's table the moment its last search has ended; start the
        playback once the columns it needs are in."""
        done[index] = result
        setting = (result.contact, result.engine)
        indices = [i for i, job in enumerate(jobs) if (job.config.contact, job.config.engine) == setting]
        if setting not in printed and all(i in done for i in indices):
            printed.add(setting)
            where = f"{'fixed' if setting[0] == 'fixed' else 'free'} foot, {setting[1]}"
            print(f"\n[{time.perf_counter() - start:.0f} s] largest allowable impulse, {where}:")
            print(format_table([done[i] for i in indices]), flush=True)
            if needed and needed <= printed and not playing and not args.no_playback:
                start_playback([done[i] for i in sorted(done)])

    results = run_sweep(
        jobs,
        workers=args.workers,
        cache=search_cache(args),
        full_length=args.full_length,
        on_result=print_setting,
    )
    table = format_table(results)
    print("\nLargest allowable impulse (thesis: Table 7-3, DIPM in Matlab with the printed push model B-7d)")
    print(table)
    summary = side_by_side(results, settings)
    checks = checks_table(results)
    print("\nLargest allowable impulse [N s] by contact mode and engine")
    print(summary)
    print("\nConstraint checks by the simulator over every step of the recovered runs of each search")
    print(checks)
    plans = plans_table(results)
    if plans:
        print("\nFailed plans (the QP ran on with the last plan), in recovered runs and in all runs")
        print(plans)
        checks += "\n\n" + plans
    limits = limit_table(results, bounds)
    print(
        "\nFixed-foot limits against the physical limit of any controller (tulip-qp bound, results/bounds),"
        " and against it with the torques freed only once the push reaches the given force"
        " (examples/reaction_bound.py)"
    )
    print(limits)
    write_json(results, out / "largest_impulse.json")
    if args.json:
        write_json(results, args.json)
    (out / "largest_impulse.txt").write_text(table + "\n\n" + summary + "\n\n" + checks + "\n\n" + limits + "\n")
    if not args.no_playback:
        if not playing:  # the columns it needs were not searched: from what was
            start_playback(results)
        print("\n" + "\n".join(playing[0].result()))
    threads.shutdown()
    print(f"done in {time.perf_counter() - start:.0f} s; outputs in {out}/")
    return 0
