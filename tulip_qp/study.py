"""What the example studies of ``examples/`` share: their command line and their fixed-width tables.

A study is a script with a few options of its own and ``--json`` (its rows as JSON); a bad option is
a one-line usage error before any work, as in ``tulip-qp`` (:func:`study_parser`, :func:`parse_study`).
Its results print as a fixed-width table whose header and rows take their widths from one list of
columns (:class:`Table`), and its rows are written by :func:`write_json`.
"""

from __future__ import annotations

import argparse
import json
import re
from collections.abc import Callable
from pathlib import Path

from tulip_qp.model import ModelError


def study_parser(doc: str) -> argparse.ArgumentParser:
    """The parser of the study whose module docstring is ``doc``: the docstring's first line as its
    description; abbreviated options refused (``--controller`` must not stand for ``--controllers``)."""
    return argparse.ArgumentParser(description=doc.split("\n")[0], allow_abbrev=False)


def parse_study(
    parser: argparse.ArgumentParser, check: Callable[[argparse.Namespace], object] | None = None
) -> argparse.Namespace:
    """Add ``--json`` to ``parser`` and parse the command line; before any work, check that the JSON
    can be written and that ``check(args)`` passes: a ``ValueError`` (or a
    :class:`~tulip_qp.model.ModelError`) of either is a one-line usage error."""
    from tulip_qp.cli import check_output

    parser.add_argument("--json", default=None, help="write the rows as JSON")
    args = parser.parse_args()
    try:
        check_output(args.json, "--json")
        if check is not None:
            check(args)
    except (ValueError, ModelError) as error:
        parser.error(str(error))
    return args


def write_json(data, path: str | None) -> None:
    """Write ``data`` as JSON (indented by 2) to ``path``, its folders made; nothing if ``path`` is None."""
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(data, indent=2))


class Table:
    """A fixed-width text table, its header and rows from one list of columns.

    ``columns`` maps each column's header to the format spec of its cells (``"<6"``, ``">6.2f"``),
    which starts with the alignment and the width the header takes too; columns stand one space
    apart. ``last`` heads an unpadded last column two spaces after the others (a reason, a unit).
    """

    def __init__(self, columns: dict[str, str], last: str | None = None) -> None:
        self.specs = tuple(columns.values())
        widths = [re.match(r"[<>^]\d+", spec).group() for spec in self.specs]
        self.header = self._join([f"{name:{width}}" for name, width in zip(columns, widths, strict=True)], last)

    def line(self, *cells, last: str | None = None) -> str:
        """One row: a cell per column, formatted by its spec, then ``last`` (if not None)."""
        return self._join([format(cell, spec) for cell, spec in zip(cells, self.specs, strict=True)], last)

    @staticmethod
    def _join(texts: list[str], last: str | None) -> str:
        return " ".join(texts) + ("" if last is None else f"  {last}")
