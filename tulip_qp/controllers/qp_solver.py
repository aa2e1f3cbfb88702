"""QP backends by name, with a persistent warm-started ProxQP.

``proxqp`` (default) keeps one ``proxsuite.proxqp.dense.QP`` per problem
size: ``init`` once, ``update`` + ``solve`` with the previous solution as the
warm start afterwards (qpsolvers would rebuild it every call). Every other
installed qpsolvers backend (``osqp``, ``daqp``, ``quadprog``, ``clarabel``,
...) goes through :func:`qpsolvers.solve_qp` with tight tolerances, so that
hard rows hold to about 1e-8 (OSQP's defaults, 1e-3, do not). Inequality
rows are scaled to unit norm first (the rows mix N, N m and rad/s^2; without
it OSQP hits its iteration cap on the hip-locked problem). A solve never
raises: :meth:`QpSolver.solve` returns ``None`` if the backend reports a
failure, hits its iteration cap or returns a non-finite point.
"""

from __future__ import annotations

import numpy as np
import qpsolvers

#: Large finite bound used where a backend does not accept infinities.
BIG = 1e9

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
    "daqp": {},
    "quadprog": {},
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0},
}


def available_backends() -> list[str]:
    """Installed backends this module can use (``proxqp`` first)."""
    installed = list(qpsolvers.available_solvers)
    names = [name for name in ("proxqp", "osqp", "daqp", "quadprog", "clarabel") if name in installed]
    return names + [name for name in installed if name not in names and name in BACKEND_OPTIONS]


def _normalise_rows(C: np.ndarray, lower: np.ndarray, upper: np.ndarray):
    """Scale each inequality row to unit norm (same feasible set); first-order solvers (OSQP) need it."""
    norms = np.linalg.norm(C, axis=1)
    norms[norms < 1e-12] = 1.0
    return C / norms[:, None], lower / norms, upper / norms


class QpSolver:
    """Solve ``min 1/2 x^T H x + g^T x`` s.t. ``A x = b``, ``l <= C x <= u`` with a named backend.

    Parameters
    ----------
    backend
        A name from :func:`available_backends`.
    max_iter
        Iteration cap of the persistent ProxQP.
    eps_abs
        Absolute tolerance of the persistent ProxQP.
    """

    def __init__(self, backend: str = "proxqp", max_iter: int = 200, eps_abs: float = 1e-9) -> None:
        if backend not in available_backends():
            raise ValueError(f"QP backend '{backend}' is not installed (available: {', '.join(available_backends())})")
        self.backend = backend
        self.max_iter = max_iter
        self.eps_abs = eps_abs
        self._proxqp: dict[tuple[int, int, int], object] = {}
        self.reset()

    def reset(self) -> None:
        """Drop warm starts and the retry count (a new run)."""
        self._proxqp.clear()
        self.retries = 0

    def solve(self, H, g, A, b, C, lower, upper, robust: bool = False) -> np.ndarray | None:
        """Solution ``x``, or ``None`` on any failure (never raises for a numerical failure).

        ``robust``: if the backend fails, retry with the installed active-set
        backends (``daqp``, ``quadprog``), which handle the badly scaled
        relaxed problem (slack weights ~1e6) better than first-order methods,
        and the rare steps where ProxQP reports a feasible problem primal
        infeasible (about 1 step in 500 of the hardest pushes). Each such
        retry is counted in ``self.retries``.
        """
        C, lower, upper = _normalise_rows(C, lower, upper)
        x = self._solve(self.backend, H, g, A, b, C, lower, upper)
        if x is None and robust:
            for backend in ("daqp", "quadprog"):
                if backend != self.backend and backend in available_backends():
                    x = self._solve(backend, H, g, A, b, C, lower, upper)
                    if x is not None:
                        self.retries += 1
                        break
        return x

    def _solve(self, backend, H, g, A, b, C, lower, upper) -> np.ndarray | None:
        try:
            if backend == "proxqp":
                x = self._solve_proxqp(H, g, A, b, C, lower, upper)
            elif backend == "osqp":
                x = self._solve_osqp(H, g, A, b, C, lower, upper)
            else:
                x = self._solve_qpsolvers(backend, H, g, A, b, C, lower, upper)
        except Exception:  # noqa: BLE001 - any backend error (e.g. OSQPException on NaN data) is a failed solve
            return None
        if x is None or not np.all(np.isfinite(x)):
            return None
        return np.asarray(x, dtype=float)

    def _solve_proxqp(self, H, g, A, b, C, lower, upper):
        import proxsuite

        n, n_eq, n_in = H.shape[0], A.shape[0], C.shape[0]
        key = (n, n_eq, n_in)
        lower = np.clip(lower, -BIG, BIG)
        upper = np.clip(upper, -BIG, BIG)
        A_ = A if n_eq else None
        b_ = b if n_eq else None
        qp = self._proxqp.get(key)
        if qp is not None:
            qp.update(H, g, A_, b_, C, lower, upper)
            qp.solve()
            if qp.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED:
                return np.array(qp.results.x)
            # a warm start can fail where a cold start succeeds (seen after fast state changes):
            # retry once from scratch before calling the step failed
        qp = proxsuite.proxqp.dense.QP(n, n_eq, n_in)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.max_iter
        qp.settings.verbose = False
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.init(H, g, A_, b_, C, lower, upper)
        qp.solve()
        if qp.results.info.status != proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED:
            self._proxqp.pop(key, None)  # a failed solver must not seed the next steps
            return None
        self._proxqp[key] = qp
        return np.array(qp.results.x)

    def _solve_osqp(self, H, g, A, b, C, lower, upper):
        """OSQP through its own API with two-sided rows (``l <= C x <= u``, equalities as ``l = u``).

        qpsolvers would split each two-sided row into two one-sided rows, which
        slows ADMM down enough to hit the iteration cap on these problems.
        """
        import osqp
        import scipy.sparse as sparse

        rows = np.vstack([C, A])
        low = np.concatenate([lower, b])
        up = np.concatenate([upper, b])
        solver = osqp.OSQP()
        options = dict(BACKEND_OPTIONS["osqp"])
        solver.setup(
            sparse.csc_matrix(np.triu(H)),
            g,
            sparse.csc_matrix(rows),
            np.clip(low, -1e30, 1e30),
            np.clip(up, -1e30, 1e30),
            **options,
        )
        result = solver.solve()
        if result.info.status not in ("solved",):
            return None
        return result.x

    def _solve_qpsolvers(self, backend, H, g, A, b, C, lower, upper):
        finite_up = upper < BIG
        finite_low = lower > -BIG
        G = np.vstack([C[finite_up], -C[finite_low]])
        h = np.concatenate([upper[finite_up], -lower[finite_low]])
        options = BACKEND_OPTIONS.get(backend, {})
        return qpsolvers.solve_qp(
            H,
            g,
            G if G.shape[0] else None,
            h if G.shape[0] else None,
            A if A.shape[0] else None,
            b if A.shape[0] else None,
            solver=backend,
            **options,
        )
