"""QP backends by name, each on a problem of fixed layout (:class:`tulip_qp.qp.problem.QpProblem`).

``daqp`` (default): DAQP's own ``daqp.solve`` (Arnström, Bemporad & Axehill 2022, a dual active-set
method), warm-started with the previous step's active set. It is exact up to round-off on these
small dense problems (8 to 10 variables, about 20 rows), costs a few microseconds, is deterministic,
and handles the Hessian's one zero direction (the heel/toe split of F_z, fixed by the foot's moment
row) with its automatic proximal regularisation. ``proxqp``: one persistent
``proxsuite.proxqp.dense.QP`` with box constraints, ``update`` + ``solve`` from the previous
solution. Every other installed qpsolvers backend (``osqp``, ``quadprog``, ``clarabel``, ...) goes
through :func:`qpsolvers.solve_qp` with tight tolerances, for the cross-backend tests and the
``--solver`` option (OSQP through its own API with two-sided rows scaled to unit norm).

A solve returns a :class:`QpSolution` with a status. If a warm-started DAQP fails, DAQP is tried
again from scratch, then the other exact backends (``retries`` counts the steps they rescued; the
order matters for determinism: ProxQP's dense solver returns one of two answers a few ulps apart for
the same problem, from one call to the next), except when DAQP has certified the
problem infeasible (its exit flag -1): an exact active-set method does not give false infeasibility
answers, and a first-order retry of a truly infeasible problem costs hundreds of iterations, which a
1 kHz loop cannot afford. Any exception a backend raises is a
failed solve, unless the solver is ``strict``: then it propagates, so that programming errors show.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import qpsolvers
from numba import njit

#: Large finite bound used where a backend does not accept infinities.
BIG = 1e9
#: DAQP's constraint flags (``sense``): a plain inequality, in the working set, at its lower bound, an equality.
DAQP_FREE, DAQP_ACTIVE, DAQP_LOWER, DAQP_EQUALITY = 0, 1, 2, 5

#: Tolerance options per qpsolvers backend (hard constraints to ~1e-8).
BACKEND_OPTIONS: dict[str, dict] = {
    "osqp": {"eps_abs": 1e-8, "eps_rel": 1e-8, "polishing": False, "max_iter": 100000, "verbose": False},
    "clarabel": {
        "tol_gap_abs": 1e-12,
        "tol_gap_rel": 1e-12,
        "tol_feas": 1e-12,
        "tol_ktratio": 1e-10,
        "max_iter": 500,
        "verbose": False,
    },
    "daqp": {"primal_tol": 1e-10},
    "quadprog": {},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
}
#: Exact backends tried, in this order, when the chosen one fails.
RETRY_ORDER = ("daqp", "proxqp", "quadprog")
#: DAQP's exit flag of a problem it proved infeasible.
DAQP_INFEASIBLE = -1
#: DAQP's primal feasibility tolerance.
DAQP_PRIMAL_TOLERANCE = BACKEND_OPTIONS["daqp"]["primal_tol"]


@njit(cache=True)
def daqp_sense(lower: np.ndarray, upper: np.ndarray, active: np.ndarray, warm: bool, sense: np.ndarray) -> None:
    """DAQP's row flags: equal bounds an equality, else the previous working set (``warm``) or free.

    Compiled (numba): as numpy calls this bookkeeping cost more than DAQP's own solve.
    """
    for row in range(len(lower)):
        if lower[row] == upper[row]:
            sense[row] = DAQP_EQUALITY
        elif warm:
            sense[row] = active[row]
        else:
            sense[row] = DAQP_FREE


@njit(cache=True)
def daqp_active_set(multipliers: np.ndarray, active: np.ndarray, sides: np.ndarray, warm: bool) -> None:
    """From a solution's multipliers, each row's active side into ``sides`` (+1 upper, ``lambda > 0``;
    -1 lower, ``< 0``; 0 free) and, with ``warm``, DAQP's working-set flags for the next solve into
    ``active`` (the row at its side, or free).

    Comparisons, not a sign: a NaN multiplier leaves its row free.
    """
    for row in range(len(multipliers)):
        value = multipliers[row]
        if value > 0.0:
            sides[row] = 1
            if warm:
                active[row] = DAQP_ACTIVE
        elif value < 0.0:
            sides[row] = -1
            if warm:
                active[row] = DAQP_ACTIVE | DAQP_LOWER
        else:
            sides[row] = 0
            if warm:
                active[row] = DAQP_FREE


def bound_sides(problem, x: np.ndarray, tolerance: float = 1e-7) -> np.ndarray:
    """Each entry of ``[x; C x]``'s active side from the primal solution alone (backends that return no
    DAQP-ordered multipliers): +1 at its upper bound, -1 at its lower one (within ``tolerance``,
    relative above 1), 0 inside; an entry with equal bounds counts as at its upper bound."""
    values = np.concatenate([x, problem.C @ x])
    upper, lower = problem.upper_all, problem.lower_all
    slack = tolerance * np.maximum(1.0, np.abs(values))  # of the finite values: an infinite bound is never hit
    at_upper = values >= upper - slack
    at_lower = values <= lower + slack
    return np.where(at_upper, 1, np.where(at_lower, -1, 0)).astype(np.int8)


def available_backends() -> list[str]:
    """Installed backends this module can use (``daqp`` first)."""
    installed = list(qpsolvers.available_solvers)
    names = [name for name in ("daqp", "proxqp", "osqp", "quadprog", "clarabel") if name in installed]
    return names + [name for name in installed if name not in names and name in BACKEND_OPTIONS]


@dataclass
class QpSolution:
    """Result of one solve: ``x`` (None unless ``status`` is ``"solved"`` or ``"retried"``) and the backend used.

    ``active`` gives, per entry of the problem's ``lower_all`` / ``upper_all`` (the variable bounds,
    then the rows), the side it is active on: +1 upper, -1 lower, 0 free. ``multipliers`` are DAQP's
    (``lambda > 0`` on an upper bound, ``< 0`` on a lower one), None for the other backends, whose
    active sets come from the rows at their bounds (:func:`bound_sides`).
    """

    x: np.ndarray | None
    status: str
    backend: str
    active: np.ndarray | None = None
    multipliers: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        """True when ``x`` is a solution."""
        return self.x is not None


class QpSolver:
    """Solve a :class:`~tulip_qp.qp.problem.QpProblem` (or its relaxed copy) with a named backend.

    Parameters
    ----------
    backend
        A name from :func:`available_backends`.
    strict
        Re-raise exceptions from the backend instead of counting them as failed solves.
    """

    def __init__(self, backend: str = "daqp", strict: bool = False) -> None:
        if backend not in available_backends():
            raise ValueError(
                f"QP backend (--solver) '{backend}' is not installed (available: {', '.join(available_backends())})"
            )
        self.backend = backend
        self.strict = strict
        self._proxqp: dict[tuple[int, int, int], object] = {}
        self.reset()

    def reset(self) -> None:
        """Drop warm starts and the retry count (a new run)."""
        self._proxqp.clear()
        self._active: np.ndarray | None = None
        self._sense: np.ndarray | None = None
        self._warm = False
        self._certified_infeasible = False
        self._multipliers: np.ndarray | None = None
        self.retries = 0

    def solve(self, problem, retry: bool = True) -> QpSolution:
        """Solve; on failure try the other exact backends if ``retry`` (module docstring)."""
        self._certified_infeasible = False
        self._multipliers = None
        warm_started = self.backend == "daqp" and self._warm
        x = self._solve(self.backend, problem, warm=True)
        if x is not None:
            return self._solution(x, "solved", self.backend, problem)
        if retry and warm_started and not self._certified_infeasible:
            # DAQP from scratch first (its failed warm start was dropped): deterministic, where ProxQP
            # returns one of two answers, a few ulps apart, for the same problem
            x = self._solve(self.backend, problem, warm=True)
            if x is not None:
                self.retries += 1
                return self._solution(x, "retried", self.backend, problem)
        if retry and not self._certified_infeasible:
            for backend in RETRY_ORDER:
                if backend != self.backend and backend in available_backends():
                    x = self._solve(backend, problem, warm=False)
                    if x is not None:
                        self.retries += 1
                        return self._solution(x, "retried", backend, problem)
        return QpSolution(None, "failed", self.backend)

    def _solution(self, x: np.ndarray, status: str, backend: str, problem) -> QpSolution:
        """The solution with its active set: DAQP's multipliers' signs, else the rows at their bounds."""
        if backend == "daqp" and self._multipliers is not None:
            return QpSolution(x, status, backend, self._sides, self._multipliers)
        return QpSolution(x, status, backend, bound_sides(problem, x))

    def _solve(self, backend: str, problem, warm: bool) -> np.ndarray | None:
        try:
            if backend == "daqp":
                x = self._solve_daqp(problem, warm)
            elif backend == "proxqp":
                x = self._solve_proxqp(problem, warm)
            elif backend == "osqp":
                x = _solve_osqp(problem)
            else:
                x = _solve_qpsolvers(backend, problem)
        except Exception:  # noqa: BLE001 - a backend's error (e.g. NaN data) is a failed solve, unless strict
            if self.strict:
                raise
            return None
        if x is None or not np.all(np.isfinite(x)):
            return None
        return x

    def _solve_daqp(self, problem, warm: bool) -> np.ndarray | None:
        import daqp

        lower, upper = problem.lower_all, problem.upper_all
        if self._sense is None or len(self._sense) != len(lower):
            self._sense = np.zeros(len(lower), dtype=np.int32)
            self._active = np.zeros(len(lower), dtype=np.int32)
            self._warm = False
        sense = self._sense
        daqp_sense(lower, upper, self._active, warm and self._warm, sense)
        x, _, exitflag, info = daqp.solve(
            problem.H, problem.g, problem.C, upper, lower, sense, primal_tol=DAQP_PRIMAL_TOLERANCE
        )
        if exitflag < 1:
            self._warm = False
            self._certified_infeasible = exitflag == DAQP_INFEASIBLE
            return None
        self._multipliers = info["lam"]
        self._sides = np.empty(len(lower), dtype=np.int8)  # the solution's own: callers may keep it
        daqp_active_set(self._multipliers, self._active, self._sides, warm)
        if warm:
            self._warm = True
        return x

    def _solve_proxqp(self, problem, warm: bool) -> np.ndarray | None:
        import proxsuite

        A, b = problem.equalities
        C, lower, upper = problem.inequalities
        n, n_eq, n_in = len(problem.g), len(b), len(lower)
        bounds = [np.clip(value, -BIG, BIG) for value in (lower, upper, problem.x_lower, problem.x_upper)]
        A_, b_ = (A, b) if n_eq else (None, None)
        key = (n, n_eq, n_in)
        qp = self._proxqp.get(key) if warm else None
        if qp is not None:
            qp.update(problem.H, problem.g, A_, b_, C, *bounds)
            qp.solve()
            if qp.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED:
                return np.array(qp.results.x)
            # a warm start can fail where a cold start succeeds: retry once from scratch
        qp = proxsuite.proxqp.dense.QP(n, n_eq, n_in, True)
        qp.settings.eps_abs = BACKEND_OPTIONS["proxqp"]["eps_abs"]
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = 200
        qp.settings.verbose = False
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.init(problem.H, problem.g, A_, b_, C, *bounds)
        qp.solve()
        if qp.results.info.status != proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED:
            self._proxqp.pop(key, None)  # a failed solver must not seed the next steps
            return None
        if warm:
            self._proxqp[key] = qp
        return np.array(qp.results.x)


def _general_rows(problem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A_eq, b_eq, C, l, u)`` for generic backends: the variable bounds as rows of ``C``, and every
    row whose two bounds are equal this step among the equalities (active-set backends such as
    quadprog fail on a pair of opposite inequalities)."""
    A, b = problem.equalities
    C, lower, upper = problem.inequalities
    rows = np.vstack([C, np.eye(len(problem.g))])
    lower = np.concatenate([lower, problem.x_lower])
    upper = np.concatenate([upper, problem.x_upper])
    equal = lower == upper
    return np.vstack([A, rows[equal]]), np.concatenate([b, lower[equal]]), rows[~equal], lower[~equal], upper[~equal]


def _solve_osqp(problem) -> np.ndarray | None:
    """OSQP through its own API with two-sided rows (``l <= C x <= u``, equalities as ``l = u``).

    qpsolvers would split each two-sided row into two one-sided rows, which slows ADMM down enough
    to hit the iteration cap; rows are scaled to unit norm (they mix N, N m and rad/s^2).
    """
    import osqp
    import scipy.sparse as sparse

    A, b, C, lower, upper = _general_rows(problem)
    rows = np.vstack([C, A])
    low = np.concatenate([lower, b])
    up = np.concatenate([upper, b])
    norms = np.linalg.norm(rows, axis=1)
    norms[norms < 1e-12] = 1.0
    solver = osqp.OSQP()
    solver.setup(
        sparse.csc_matrix(np.triu(problem.H)),
        problem.g,
        sparse.csc_matrix(rows / norms[:, None]),
        np.clip(low / norms, -1e30, 1e30),
        np.clip(up / norms, -1e30, 1e30),
        **BACKEND_OPTIONS["osqp"],
    )
    result = solver.solve()
    if result.info.status != "solved":
        return None
    return result.x


def _solve_qpsolvers(backend: str, problem) -> np.ndarray | None:
    """Any other qpsolvers backend, one-sided rows of the finite bounds."""
    A, b, C, lower, upper = _general_rows(problem)
    finite_up, finite_low = np.isfinite(upper), np.isfinite(lower)
    G = np.vstack([C[finite_up], -C[finite_low]])
    h = np.concatenate([upper[finite_up], -lower[finite_low]])
    return qpsolvers.solve_qp(
        problem.H,
        problem.g,
        G if len(h) else None,
        h if len(h) else None,
        A if len(b) else None,
        b if len(b) else None,
        solver=backend,
        **BACKEND_OPTIONS.get(backend, {}),
    )
