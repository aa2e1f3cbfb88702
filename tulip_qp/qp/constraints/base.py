"""What a QP constraint is: hard rows ``l <= C x <= u``, or bounds on some variables, on ``x = [a, lambda, f]``."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from tulip_qp.qp.state import StepState


class Constraint(Protocol):
    """Hard rows ``lower <= C x <= upper`` built from the current :class:`StepState`.

    ``equality`` constraints have ``lower = upper`` on every row at every step. The arrays are
    allocated when the constraint is built; a :class:`tulip_qp.qp.problem.QpProblem` replaces them
    by views of its stacked arrays, so that :meth:`compute` writes the step's values in place. A
    row that does not apply this step has infinite bounds (or, for a variable forced to a value,
    equal ones). ``labels`` (optional) names each row's lower and upper side in the vocabulary of
    :mod:`tulip_qp.explain.active_constraints` (``""``: a row whose activity says nothing, e.g. an equality).
    """

    name: str
    equality: bool
    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    labels: list[tuple[str, str]]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Write this step's rows and return ``(C, lower, upper)``."""


class VariableBounds(Protocol):
    """Bounds ``lower <= x[variables] <= upper`` built from the current :class:`StepState`; ``labels`` as
    for :class:`Constraint`, one pair per variable."""

    name: str
    variables: np.ndarray
    labels: list[tuple[str, str]]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """This step's ``(lower, upper)``."""
