"""Subcommands ``view`` and ``plot`` of ``tulip-qp`` (registered by :func:`register`).

``tulip-qp view RUN.npz [RUN2.npz ...] [--html FILE] [--serve] [--port N] [--filmstrip PNG] [--screenshot PNG]``
    Side-by-side meshcat playback: ``--html`` writes a self-contained page,
    ``--serve`` serves it live until Ctrl-C, ``--filmstrip`` writes the key
    frames of every run as one PNG, ``--screenshot`` the page as a window of
    ``--window`` shows it at ``--at`` seconds (both drawn by a headless
    Chromium); with none of these, ``--html view.html`` is assumed.
``tulip-qp plot RUN.npz ... --out DIR [--results SWEEP.json] [--json PATH]``
    Thesis-style figures (PNG and PDF) in DIR.

``--json -`` prints a machine-readable summary on stdout, ``--json PATH``
writes it to a file. Also runnable alone as ``python -m tulip_qp.viz.cli``.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

from tulip_qp.cli import check_output
from tulip_qp.cli_options import print_written
from tulip_qp.simulation import RunLog

EXIT_OK, EXIT_ERROR, EXIT_USAGE = 0, 1, 2


def _load_logs(paths: list[str]) -> list[RunLog]:
    return [RunLog.load(path) for path in paths]


def _load_results(path: str):
    """A sweep's JSON; ``ValueError`` naming ``--results`` if it cannot be read."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (ValueError, OSError) as error:
        raise ValueError(f"--results {path}: cannot read a sweep's JSON ({error})") from error


def _emit(summary: dict, target: str | None) -> None:
    """Write ``summary`` as JSON to ``target`` (``-`` = stdout); nothing if None."""
    if target is None:
        return
    text = json.dumps(summary, indent=2)
    if target == "-":
        print(text, flush=True)
    else:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        Path(target).write_text(text + "\n", encoding="utf-8")


def cmd_view(args: argparse.Namespace) -> int:
    """``view``: HTML export and/or live meshcat server for the given run logs."""
    from tulip_qp.viz.meshcat_export import write_html
    from tulip_qp.viz.meshcat_playback import PlaybackOptions
    from tulip_qp.viz.meshcat_server import PortInUseError, serve

    try:
        if not 1 <= args.port <= 65535:
            raise ValueError(f"--port must be in 1..65535, got {args.port}")
        check_output(args.html, "--html")
        check_output(args.json, "--json")
        check_output(args.filmstrip, "--filmstrip")
        check_output(args.screenshot, "--screenshot")
        window = _pictures_settings(args)
        options = PlaybackOptions(
            fps=args.fps,
            speed=args.speed,
            duration=args.duration,
            fall_time=args.fall_time,
            loop=not (args.once or args.autoplay),
            autoplay=args.autoplay,
        )
        logs = _load_logs(args.runs)
        end = max((float(log.t[-1]) for log in logs if len(log.t)), default=0.0)
        if args.screenshot is not None and args.at > end:  # --at places the screenshot
            raise ValueError(f"--at {args.at} s is after the end of every run ({end:.3f} s)")
    except ValueError as error:
        print(f"tulip-qp view: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    pictures = args.filmstrip is not None or args.screenshot is not None
    html = args.html if args.html is not None or args.serve or pictures else "view.html"
    summary: dict = {"command": "view", "inputs": args.runs}
    if html is not None:
        written = write_html(logs, html, options)
        summary.update(written)
        if args.json != "-":
            print(f"wrote {written['html']} ({written['bytes'] / 1e6:.2f} MB, {written['frames']} frames)")
    if pictures and _write_pictures(args, logs, options, window, summary) != EXIT_OK:
        return EXIT_ERROR
    if not args.serve:
        _emit(summary, args.json)
        return EXIT_OK

    def announce(served: dict) -> None:
        summary.update({key: served[key] for key in ("web_url", "zmq_url", "frames", "fps", "duration_s")})
        if args.json is None:
            print(f"meshcat viewer: {served['web_url']}  (ZMQ {served['zmq_url']}); Ctrl-C to stop", flush=True)
        _emit(summary, args.json)

    try:
        serve(logs, port=args.port, options=options, announce=announce)
    except (PortInUseError, ValueError) as error:
        print(f"tulip-qp view: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    return EXIT_OK


def _pictures_settings(args: argparse.Namespace) -> tuple[int, int]:
    """The ``--window`` size; ``ValueError`` naming the option for a bad size, time or picture file name."""
    for option, path in (("--filmstrip", args.filmstrip), ("--screenshot", args.screenshot)):
        if path is not None:
            _check_writable(Path(path), option)
    if not (math.isfinite(args.at) and 0.0 <= args.at <= 3600.0):  # an hour: longer than any run
        raise ValueError(f"--at must be a time in [0, 3600] s, got {args.at}")
    match = re.fullmatch(r"(\d+)x(\d+)", args.window)
    if match is None or not all(100 <= int(side) <= 8000 for side in match.groups()):
        raise ValueError(f"--window must be WIDTHxHEIGHT in pixels (100 to 8000 each), got '{args.window}'")
    return int(match.group(1)), int(match.group(2))


def _check_writable(path: Path, option: str) -> None:
    """``ValueError`` naming ``option`` unless ``path`` is a .png file that can be written (tried, then removed)."""
    if path.suffix.lower() != ".png":
        raise ValueError(f"{option} {path}: must be a .png file")
    existed = path.exists()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "ab"):
            pass
    except OSError as error:
        raise ValueError(f"{option} {path}: cannot be written ({error.strerror or error})") from error
    if not existed:
        path.unlink()


def _write_pictures(args: argparse.Namespace, logs: list[RunLog], options, window: tuple[int, int], summary: dict):
    """``--filmstrip`` and ``--screenshot`` through one headless Chromium; a one-line error if it fails."""
    from tulip_qp.viz.chromium import ChromiumError, HeadlessChromium
    from tulip_qp.viz.filmstrip import write_filmstrip, write_screenshot

    try:
        with HeadlessChromium() as browser:
            if args.filmstrip is not None:
                summary["filmstrip"] = write_filmstrip(logs, args.filmstrip, options, browser=browser)
            if args.screenshot is not None:
                shot = write_screenshot(logs, args.screenshot, window, args.at, options, browser=browser)
                summary["screenshot"] = shot
    except (ChromiumError, OSError) as error:
        print(f"tulip-qp view: error: {error}", file=sys.stderr)
        return EXIT_ERROR
    if args.json != "-":
        for key in ("filmstrip", "screenshot"):
            if key in summary:
                print(f"wrote {summary[key][key]} ({summary[key]['bytes'] / 1e3:.0f} kB)")
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    """``plot``: thesis-style figures of the given run logs (and of a sweep's results) into ``--out``."""
    from tulip_qp.viz.plots import plot_largest_impulse, plot_runs

    try:
        check_output(args.out, "--out", directory=True)
        check_output(args.json, "--json")
        if not args.runs and not args.results:
            raise ValueError("nothing to plot: give run logs (.npz) or --results")
        logs = _load_logs(args.runs)
        if args.results is not None and not args.results.strip():
            raise ValueError("--results is empty: give a sweep's JSON file")
        results = _load_results(args.results) if args.results else None
    except ValueError as error:
        print(f"tulip-qp plot: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    files = [str(path) for path in plot_runs(logs, args.out)] if logs else []
    if results is not None:
        rows = results.get("results", results) if isinstance(results, dict) else results
        files += [str(path) for path in plot_largest_impulse(rows, args.out)]
    summary = {
        "command": "plot",
        "inputs": args.runs,
        "files": [{"path": path, "bytes": Path(path).stat().st_size} for path in files],
    }
    if args.json != "-":
        print_written(files)
    _emit(summary, args.json)
    return EXIT_OK


def register(subparsers) -> None:
    """Add the ``view`` and ``plot`` subcommands to an argparse ``subparsers`` object."""
    from tulip_qp.cli_options import add

    view = subparsers.add_parser("view", help="side-by-side meshcat playback of run logs (HTML file or live server)")
    view.add_argument("runs", nargs="+", help="run logs (.npz) written by 'tulip-qp simulate' or RunLog.save")
    view.add_argument(
        "--html", default=None, help="write a self-contained HTML file (default view.html without --serve)"
    )
    view.add_argument("--serve", action="store_true", help="serve the scene with a meshcat server until Ctrl-C")
    view.add_argument("--port", type=int, default=7000, help="web port of the meshcat server (default 7000)")
    view.add_argument("--fps", type=float, default=50.0, help="animation frames per second (default 50)")
    view.add_argument("--speed", type=float, default=1.0, help="playback speed, 1 = real time (default 1)")
    view.add_argument("--duration", type=float, default=None, help="simulated seconds shown (default: longest run)")
    view.add_argument(
        "--fall-time", type=float, default=2.0, help="seconds a fallen robot is shown tipping over (default 2)"
    )
    view.add_argument("--once", action="store_true", help="the page's loop switch starts off")
    view.add_argument(
        "--autoplay", action="store_true", help="start playing (once) on load; else the page opens paused at t = 0"
    )
    view.add_argument(
        "--filmstrip", default=None, metavar="PNG", help="key frames of every run side by side (headless Chromium)"
    )
    view.add_argument("--screenshot", default=None, metavar="PNG", help="the page as --window shows it at --at s")
    view.add_argument("--window", default="1400x800", help="window size of --screenshot (default 1400x800)")
    view.add_argument("--at", type=float, default=1.0, help="simulated time of --screenshot in s (default 1)")
    add(view, "view", "--json", json="machine-readable summary to this file (- for standard output)")
    view.set_defaults(func=cmd_view)

    plot = subparsers.add_parser("plot", help="thesis-style figures (PNG and PDF) of run logs")
    plot.add_argument("runs", nargs="*", help="run logs (.npz)")
    plot.add_argument("--out", required=True, help="output folder")
    plot.add_argument("--results", default=None, help="sweep JSON (list of {model, controller, max_impulse_Ns, ...})")
    add(plot, "plot", "--json", json="machine-readable summary to this file (- for standard output)")
    plot.set_defaults(func=cmd_plot)


def main(argv: list[str] | None = None) -> int:
    """Run ``view`` / ``plot`` without the rest of the ``tulip-qp`` command line."""
    parser = argparse.ArgumentParser(prog="python -m tulip_qp.viz.cli")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
