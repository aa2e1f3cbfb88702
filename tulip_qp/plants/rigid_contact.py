"""Rigid heel/toe contact by time stepping: unilateral, Coulomb friction, solved for impulses each step.

The velocity-level contact of Moreau, Stewart & Trinkle and Anitescu (the
scheme behind MuJoCo's, Drake's and Pinocchio 4's constraint solvers), for
the two sole edges of a flat foot. Over a time step h the contact impulses
``lambda = [l_x_heel, l_z_heel, l_x_toe, l_z_toe]`` (N s, world axes) change
the velocity from the contact-free ``v_free`` to

    v+ = v_free + M^-1 J^T lambda,        c = J v+ = c_free + G lambda,

with the heel and toe point Jacobians ``J`` (rows x and z, Pinocchio), the
Delassus matrix ``G = J M^-1 J^T`` and ``c_free = J v_free``. Per point:

- normal: ``l_z >= 0``, ``c_z >= c_min`` and ``l_z (c_z - c_min) = 0``
  (Signorini at the velocity level). ``c_min = -gap / h`` for a point above
  the ground (it may land within the step, not pass through), and
  ``+beta depth / h`` for a point that has sunk in (a gentle push back, so
  round-off does not accumulate into penetration);
- tangential: ``|l_x| <= mu l_z``; sticking (``c_x = 0``) inside the cone,
  sliding against ``c_x`` on its edge.

Two points have 4 x 4 = 16 contact modes (each point off, sticking, or
sliding either way); the solver tries them, the likeliest first (both
sticking, then one edge off: the foot tipping), solves the mode's linear
equations and keeps the first whose impulses and velocities satisfy every
condition: the exact solution of the complementarity problem, to machine
precision, with no iteration count to tune. If none does (possible for
frictional contact, never seen here), projected Gauss-Seidel, the method
of Pinocchio 4's ``PGSConstraintSolver``, gives the answer. The impulses do no
positive work: with ``l_z (c_z - c_min) = 0`` and friction opposing
sliding, ``lambda . (c_free + c) / 2 <= 0`` for a point that touches
(:meth:`RigidContact.work`, tested).
"""

from __future__ import annotations

import numpy as np
from numba import njit

MODES = ("stick", "off", "slide+", "slide-")  # slide+: the point slides towards +x, friction pushes -x


@njit(cache=True)
def mode_impulses(
    delassus: np.ndarray, free_velocity: np.ndarray, c_min: np.ndarray, mu: float, impulses: np.ndarray
) -> bool:
    """Try the 16 modes of :data:`MODES` per point (heel, toe) in order; write the first valid one's impulses.

    Compiled (numba): the enumeration was 80 % of a free-foot step in Python (about 130 us a mode).
    Returns False if no mode satisfies every condition (``impulses`` is then left as it is).
    """
    basis = np.zeros((4, 4))
    rows = np.zeros(4, dtype=np.int64)
    targets = np.zeros(4)
    for heel in range(4):
        for toe in range(4):
            modes = (heel, toe)
            n = _mode_unknowns(modes, c_min, mu, basis, rows, targets)
            trial = _mode_solution(delassus, free_velocity, basis, rows, targets, n)
            if _mode_holds(modes, delassus, free_velocity, c_min, mu, rows, targets, n, trial):
                impulses[:] = trial
                return True
    return False


@njit(cache=True)
def _mode_unknowns(modes, c_min, mu, basis, rows, targets) -> int:
    """The unknowns of the contact ``modes`` (heel's, toe's): l_z of each point not off, and l_x of each
    sticking point (l_x = -+mu l_z when sliding), as the columns of ``basis`` (impulses per unknown), the
    velocity ``rows`` they fix and the ``targets`` of those rows; returns their number."""
    n = 0
    basis[:, :] = 0.0
    for point in range(2):
        mode = modes[point]
        if mode == 1:  # off
            continue
        tangential, normal = 2 * point, 2 * point + 1
        basis[normal, n] = 1.0
        if mode == 2:  # slide+
            basis[tangential, n] = -mu
        elif mode == 3:  # slide-
            basis[tangential, n] = mu
        rows[n] = normal
        targets[n] = c_min[point]
        n += 1
        if mode == 0:  # stick
            basis[tangential, n] = 1.0
            rows[n] = tangential
            targets[n] = 0.0
            n += 1
    return n


@njit(cache=True)
def _mode_solution(delassus, free_velocity, basis, rows, targets, n) -> np.ndarray:
    """The impulses of a mode of ``n`` unknowns (:func:`_mode_unknowns`) that bring its rows to their targets."""
    trial = np.zeros(4)
    if n > 0:
        system = np.zeros((n, n))
        right = np.zeros(n)
        for i in range(n):
            right[i] = targets[i] - free_velocity[rows[i]]
            for j in range(n):
                for k in range(4):
                    system[i, j] += delassus[rows[i], k] * basis[k, j]
        # both edges sticking constrain a rigid foot's x twice (G has rank 3): the least-norm
        # impulses share the tangential one equally instead of squeezing the sole
        unknowns = np.linalg.lstsq(system, right, rcond=1e-10)[0]
        for k in range(4):
            for j in range(n):
                trial[k] += basis[k, j] * unknowns[j]
    return trial


@njit(cache=True)
def _mode_holds(modes, delassus, free_velocity, c_min, mu, rows, targets, n, trial) -> bool:
    """The mode's impulses ``trial`` solve its equations and meet every condition of the module docstring."""
    slack = 1e-12
    velocity = free_velocity + delassus @ trial
    for i in range(n):  # the mode's equations have no solution if lstsq returned a best fit
        if abs(velocity[rows[i]] - targets[i]) > 1e-9:
            return False
    for point in range(2):
        mode = modes[point]
        tangential, normal = 2 * point, 2 * point + 1
        if mode == 1:
            valid = velocity[normal] >= c_min[point] - slack
        elif trial[normal] < -slack:
            valid = False
        elif mode == 0:
            valid = abs(trial[tangential]) <= mu * trial[normal] + slack
        elif mode == 2:
            valid = velocity[tangential] >= -slack
        else:
            valid = velocity[tangential] <= slack
        if not valid:
            return False
    return True


@njit(cache=True)
def contact_step(inverse, jacobian, q, v, free_acceleration, h, gaps, mu, baumgarte, impulses, q_next, v_next):
    """One semi-implicit Euler step with the contact impulses (module docstring), all in place.

    ``inverse`` is M^-1 with its upper triangle filled (as Pinocchio leaves it), ``jacobian`` the
    heel's and toe's rows x, z (4 x nv), ``gaps`` their heights above the ground (m). Writes the
    impulses (N s), ``q_next = q + h v_next`` and ``v_next = v_free + M^-1 J^T lambda``; returns the
    impulses' work (J), or NaN if no contact mode holds (then only the Delassus data are valid:
    the caller solves by :meth:`RigidContact.solve` instead). Compiled (numba): as numpy products
    of these 4 x 5 matrices the step cost three times Pinocchio's calls around it.
    """
    nv = v.size
    for i in range(nv):  # Pinocchio fills the upper triangle only
        for j in range(i):
            inverse[i, j] = inverse[j, i]
    mapped = inverse @ jacobian.T
    v_free = v + h * free_acceleration
    c_free = jacobian @ v_free
    delassus = jacobian @ mapped
    c_min = np.empty(2)
    for point in range(2):
        c_min[point] = -gaps[point] / h if gaps[point] > 0.0 else -baumgarte * gaps[point] / h
    if not mode_impulses(delassus, c_free, c_min, mu, impulses):
        return np.nan
    v_next[:] = v_free + mapped @ impulses
    q_next[:] = q + h * v_next
    c_next = jacobian @ v_next
    return impulses @ (c_free + c_next) / 2.0


class RigidContact:
    """The two-point contact impulses by mode enumeration, PGS as a fallback (module docstring).

    Parameters
    ----------
    friction
        Coulomb coefficient mu (-).
    baumgarte
        ``beta`` (-), fraction of a penetration removed per step.
    tolerance
        Largest impulse change (N s) at which the iteration stops.
    max_iterations
        Cap on the sweeps (each sweep is exact on its point).
    """

    def __init__(
        self, friction: float, baumgarte: float = 0.2, tolerance: float = 1e-12, max_iterations: int = 200
    ) -> None:
        self.friction = friction
        self.baumgarte = baumgarte
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.iterations = 0

    def minimum_normal_velocity(self, gaps: np.ndarray, h: float) -> np.ndarray:
        """``c_min`` (m/s) of each point from its gap above the ground (m; < 0: sunk in)."""
        # per point in plain floats: np.where on two entries costs ~15 us, a quarter of the contact solve
        return np.array([-gap / h if gap > 0.0 else -self.baumgarte * gap / h for gap in gaps.tolist()])

    def solve(self, delassus: np.ndarray, free_velocity: np.ndarray, gaps: np.ndarray, h: float) -> np.ndarray:
        """Impulses ``[l_x_heel, l_z_heel, l_x_toe, l_z_toe]`` (N s) for one step of length h."""
        c_min = self.minimum_normal_velocity(gaps, h)
        impulses = np.zeros(4)
        if mode_impulses(delassus, free_velocity, c_min, self.friction, impulses):
            self.iterations = 0
            return impulses
        return self._gauss_seidel(delassus, free_velocity, c_min)

    def _gauss_seidel(self, delassus: np.ndarray, free_velocity: np.ndarray, c_min: np.ndarray) -> np.ndarray:
        """Projected Gauss-Seidel sweeps, each exact on its point, until the impulses settle."""
        impulses = np.zeros(4)
        iteration = 0
        for iteration in range(self.max_iterations):  # noqa: B007 - the count is reported
            change = 0.0
            for point in range(2):
                tangential, normal = 2 * point, 2 * point + 1
                velocity = free_velocity[normal] + delassus[normal] @ impulses
                value = max(0.0, impulses[normal] - (velocity - c_min[point]) / delassus[normal, normal])
                change = max(change, abs(value - impulses[normal]))
                impulses[normal] = value
                velocity = free_velocity[tangential] + delassus[tangential] @ impulses
                limit = self.friction * impulses[normal]
                value = float(
                    np.clip(impulses[tangential] - velocity / delassus[tangential, tangential], -limit, limit)
                )
                change = max(change, abs(value - impulses[tangential]))
                impulses[tangential] = value
            if change <= self.tolerance:
                break
        self.iterations = iteration + 1
        return impulses

    @staticmethod
    def work(impulses: np.ndarray, free_velocity: np.ndarray, velocity: np.ndarray) -> float:
        """Work (J) of the impulses over the step: ``lambda . (c_free + c) / 2``; never positive."""
        return float(impulses @ (free_velocity + velocity) / 2.0)
