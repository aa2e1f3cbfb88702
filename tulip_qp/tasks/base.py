"""What a QP task is: weighted least-squares rows on the decision variables ``x = [a, lambda]``."""

from __future__ import annotations

from typing import Protocol

from tulip_qp.qp_problem import QpProblem, StepState


class Task(Protocol):
    """A soft objective ``weight ||A x - b||^2`` built from the current :class:`StepState`."""

    name: str
    weight: float

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Add this task's cost rows to ``problem``."""
