"""What a QP constraint is: hard rows on the decision variables ``x = [a, lambda]``."""

from __future__ import annotations

from typing import Protocol

from tulip_qp.qp_problem import QpProblem, StepState


class Constraint(Protocol):
    """Hard equality or inequality rows built from the current :class:`StepState`."""

    name: str

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Add this constraint's rows to ``problem``."""
