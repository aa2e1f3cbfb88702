"""One vocabulary on the command line: every subcommand takes a shared option as ``tulip_qp.cli_options`` defines
it, plurals take several values, every default is in ``--help``, and ``docs/cli.md`` lists the vocabulary."""

import argparse
import re
from pathlib import Path

import pytest

from tulip_qp.cli import build_parser
from tulip_qp.cli_options import OWN_DEFAULTS, VOCABULARY

#: Options that take several values and whose name is not an English plural of its own.
SEVERAL_VALUES_BY_NATURE = {"--grid-ms", "--push-heights", "--gain-sets", "--tables"}


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    (subparsers,) = [action for action in parser._actions if isinstance(action, argparse._SubParsersAction)]
    return dict(subparsers.choices)


def _options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {
        action.option_strings[-1]: action
        for action in parser._actions
        if action.option_strings and not isinstance(action, argparse._HelpAction)
    }


SUBCOMMANDS = _subcommands()


def test_every_subcommand_is_there():
    assert {"simulate", "sweep", "info", "compare", "explain", "bound", "atlas", "experiment"} <= set(SUBCOMMANDS)


@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_shared_options_are_the_vocabulary_s(command):
    """Name, values, type, action and default as defined once (the stated own defaults aside)."""
    for name, action in _options(SUBCOMMANDS[command]).items():
        if name not in VOCABULARY:
            continue
        spec = VOCABULARY[name]
        default = spec.get("default", False if spec.get("action") == "store_true" else None)
        expected = OWN_DEFAULTS.get((command, name), (default,))[0]
        if name == "--cache":  # the stored results' folder, read where the option is added
            from tulip_qp.limit_cache import LIMITS_DIR

            assert action.default == str(LIMITS_DIR), (command, name)
        elif name == "--out" and action.required:
            pass  # a command that cannot run without an output folder has no default
        else:
            assert action.default == expected, (command, name, action.default)
        flag = spec.get("action") == "store_true"
        assert action.nargs == (0 if flag else spec.get("nargs")), (command, name)
        assert tuple(action.choices or ()) == tuple(spec.get("choices") or ()), (command, name)
        assert action.type is spec.get("type"), (command, name)
        assert isinstance(action, argparse._StoreTrueAction) == (spec.get("action") == "store_true"), (command, name)


def test_an_option_of_several_subcommands_is_defined_once():
    """Any option name two subcommands share is a vocabulary entry, not two definitions."""
    seen: dict[str, list[str]] = {}
    for command, parser in SUBCOMMANDS.items():
        for name in _options(parser):
            seen.setdefault(name, []).append(command)
    # the simulation's own options, shared by simulate and sweep through one function (cli._add_common;
    # --actuator and --sensing also by info, through cli._hardware_options)
    common = {"--body-point", "--transition-time", "--cop-limit", "--substeps", "--contact-model", "--friction"}
    common |= {"--actuator", "--sensing", "--disturbance", "--impulse", "--csv", "--no-playback", "--hip"}
    shared = {name: commands for name, commands in seen.items() if len(commands) > 1}
    assert set(shared) - set(VOCABULARY) <= common, {n: shared[n] for n in set(shared) - set(VOCABULARY) - common}


@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_plurals_take_several_values_and_singulars_one(command):
    for name, action in _options(SUBCOMMANDS[command]).items():
        several = action.nargs in ("+", "*")
        if several:
            assert name.endswith("s") or name in SEVERAL_VALUES_BY_NATURE, (command, name)
        if name in VOCABULARY and name.endswith("s") and name[:-1] in VOCABULARY:
            assert several, (command, name)  # --models, --controllers, ... next to --model, ...


@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_every_default_is_in_the_help(command):
    """An option with a default other than "none" says it in its help (flags and required options aside)."""
    for name, action in _options(SUBCOMMANDS[command]).items():
        if action.default in (None, False) or action.required or isinstance(action, argparse._StoreTrueAction):
            continue
        assert action.help and "default" in action.help, (command, name, action.help)


def test_the_documentation_lists_the_vocabulary():
    text = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    table = text[text.index("## One vocabulary") :]
    for name in VOCABULARY:
        assert re.search(rf"`{re.escape(name)}`", table), name
