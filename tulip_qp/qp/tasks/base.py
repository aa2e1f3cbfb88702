"""What a QP task is: weighted least-squares rows on the decision variables ``x = [a, lambda, f]``."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from tulip_qp.qp.state import StepState


class Task(Protocol):
    """A soft objective ``sum_i w_i (A_i x - b_i)^2`` over its rows, built from the current :class:`StepState`.

    ``A`` (rows x nx), ``b`` and ``weights`` are allocated when the task is built; a
    :class:`tulip_qp.qp.problem.QpProblem` replaces them by views of its stacked arrays, so that
    :meth:`compute` writes the step's values in place.
    """

    name: str
    A: np.ndarray
    b: np.ndarray
    weights: np.ndarray

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """Write this step's rows into ``A`` and ``b`` and return them."""
