"""The command line's one vocabulary: each option that more than one subcommand takes, defined once.

A name in the plural takes several values, a singular one one value; every subcommand that takes an
option takes it with the definition below (name, default, values, help), except the defaults of
:data:`OWN_DEFAULTS`, each for its stated reason. ``tests/test_cli_vocabulary.py`` walks every
subcommand's parser and checks it; ``docs/cli.md`` lists the vocabulary.
"""

from __future__ import annotations

import argparse

from tulip_qp.controllers import CONTROLLERS
from tulip_qp.controllers.gains import PRESETS
from tulip_qp.push import DEFAULT_SIGMA, DIRECTIONS, PUSH_MODELS
from tulip_qp.simulation import CONTACTS, ENGINES


def direction(value: str) -> int:
    """``forward`` -> +1, ``backward`` -> -1 (argparse's ``type`` of ``--direction``)."""
    if value not in DIRECTIONS:
        raise argparse.ArgumentTypeError(f"invalid choice: '{value}' (choose from forward, backward)")
    return DIRECTIONS[value]


def _folder_of_limits() -> str:
    from tulip_qp.limit_cache import LIMITS_DIR

    return str(LIMITS_DIR)


VOCABULARY: dict[str, dict] = {
    "--model": {"default": "dipm", "help": "dipm, tulip (packaged URDFs) or a URDF path (default: dipm)"},
    "--models": {"nargs": "+", "default": ["dipm", "tulip"], "help": "dipm, tulip or URDF paths (default: both)"},
    "--controllers": {
        "nargs": "+",
        "default": list(CONTROLLERS),
        "choices": CONTROLLERS,
        "help": "controllers (default: all six)",
    },
    "--push-frame": {"default": "push", "help": "frame the push acts at, or trunk_com (default: push)"},
    "--push-model": {
        "default": "force",
        "choices": PUSH_MODELS,
        "help": "force: correct physics; thesis-printed: Appendix B-7d as printed (default: force)",
    },
    "--sigma": {"type": float, "default": DEFAULT_SIGMA, "help": "Gaussian push width in s (default 0.08/6)"},
    "--direction": {
        "type": direction,
        "default": 1,
        "metavar": "{forward,backward}",
        "help": "push towards the toe or the heel (default: forward)",
    },
    "--directions": {
        "nargs": "+",
        "default": list(DIRECTIONS),
        "choices": tuple(DIRECTIONS),
        "help": "push directions (default: both)",
    },
    "--gains": {
        "default": "table-7-2",
        "choices": tuple(sorted(PRESETS)),
        "help": "VMC gain preset (default table-7-2)",
    },
    "--solver": {"default": "daqp", "help": "QP backend of the QP and MPC controllers (default: daqp)"},
    "--contact": {
        "default": "fixed",
        "choices": CONTACTS,
        "help": "fixed: the foot welded to the ground; foot: a free foot that can tip, slide or lift (default fixed)",
    },
    "--contacts": {
        "nargs": "+",
        "default": list(CONTACTS),
        "choices": CONTACTS,
        "help": "contact modes (default: both)",
    },
    "--engine": {
        "default": "pinocchio",
        "choices": ENGINES,
        "help": "physics engine (default pinocchio; mujoco: pip install -e '.[mujoco]')",
    },
    "--engines": {
        "nargs": "+",
        "default": list(ENGINES),
        "choices": ENGINES,
        "help": "physics engines (default: both, MuJoCo where installed)",
    },
    "--sensing-seed": {"type": int, "default": 0, "help": "seed of the sensing noise (default 0)"},
    "--step": {
        "type": float,
        "default": 0.16,
        "help": "width of a search's start bracket from the estimate in N s (default 0.16)",
    },
    "--max-impulse": {
        "type": float,
        "default": None,
        "help": "largest impulse a search tries in N s (default 20, rod 10)",
    },
    "--cache": {
        "default": None,  # filled from tulip_qp.limit_cache when added (it reads the environment)
        "help": "folder of stored search results to start from and update (default: the repository's results/limits)",
    },
    "--no-cache": {"action": "store_true", "help": "start every search from the estimate; store nothing"},
    "--full-length": {
        "action": "store_true",
        "help": "run every push to its end, not only until its outcome is decided",
    },
    "--bound-dir": {"default": None, "help": "folder of the stored bounds (default: the repository's results/bounds)"},
    "--workers": {"type": int, "default": None, "help": "processes (default: all cores)"},
    "--json": {"default": None, "help": "write the results as JSON to this file (- for standard output)"},
    "--out": {"default": None, "help": "folder for the outputs (figures, tables, logs)"},
    "--quiet": {"action": "store_true", "help": "no progress bar or progress lines"},
}

#: (subcommand, option): the default it has instead of the vocabulary's, and why.
OWN_DEFAULTS: dict[tuple[str, str], tuple[object, str]] = {
    ("experiment", "--model"): ("tulip", "the thesis's experiment is on TULip"),
    ("simple-models", "--model"): ("thesis", "chapter 5's parameters are the thesis's own, not a URDF's"),
    ("compare", "--out"): ("compare_output", "the main job always writes its tables, plots and playback"),
}


def print_written(paths) -> None:
    """One line ``wrote PATH`` per file written: what every subcommand prints of its outputs."""
    for path in paths:
        print(f"wrote {path}")


def subcommand(subparsers, run, summary: str, description: str | None = None) -> argparse.ArgumentParser:
    """Add the subcommand that ``run(args)`` runs (``cmd_simple_models``: ``simple-models``), with its
    one-line ``summary`` (its ``--help`` line in the list) and ``description``; its parser, for the options."""
    name = run.__name__.removeprefix("cmd_").replace("_", "-")
    parser = subparsers.add_parser(name, help=summary, description=description)
    parser.set_defaults(func=run)
    return parser


def add(parser: argparse.ArgumentParser, command: str, *names: str, **help_texts: str) -> None:
    """Add the vocabulary's options ``names`` to ``parser`` of subcommand ``command``.

    ``help_texts`` may say what an option means there (keyword: the option's name without dashes,
    ``-`` as ``_``); its name, values and default stay the vocabulary's (:data:`OWN_DEFAULTS` aside).
    """
    for name in names:
        options = dict(VOCABULARY[name])
        if name == "--cache":
            options["default"] = _folder_of_limits()
        if (command, name) in OWN_DEFAULTS:
            options["default"] = OWN_DEFAULTS[command, name][0]
        key = name[2:].replace("-", "_")
        if key in help_texts:
            options["help"] = help_texts[key]
        if isinstance(options.get("default"), list):
            options["default"] = list(options["default"])
        parser.add_argument(name, **options)
