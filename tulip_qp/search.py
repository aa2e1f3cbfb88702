"""The largest-push search as a fixed sequence of pushes: verify a start bracket, widen it, bisect it.

The search looks for the edge of recovery: an impulse ``low`` that was recovered and an impulse
``high`` that fell, no more than ``tolerance`` apart. It starts from a bracket ``(a, b)`` that it
believes holds the edge (a stored result of the same settings, the result of the same controller
in another contact mode or engine, or the linear-pendulum estimate, :mod:`tulip_qp.limit_cache`)
and trusts it only after running both ends:

1. run ``a``; if it recovers, run ``b``;
2. widen while an end disagrees: while ``low`` recovers, run ``low + w`` (if ``a`` fell: ``high - w``)
   with ``w`` the bracket's width, doubling at each further step (never past ``maximum``, never
   below 0 N s);
3. bisect ``(low, high)`` down to ``tolerance``;
4. **guard** the edge: run pushes at 25, 50 and 75 % of ``low``, lowest first (they settle fast, so
   they are cheap). Where the outcome is not monotonic, a smaller push can fall while a larger one is
   recovered; a guard that falls becomes the new ``high``, the edge is bisected again between it and
   the guard below it, and the result says the outcome was not monotonic (``guard_fell``).

A stored bracket of the same settings costs two runs: both ends agree with it, and then the guards'
outcomes stored with it stand for the guards (a search that moved off its stored bracket runs its
guards); a start off by ``d`` costs about ``2 log2(d / w)`` more, and three guards. The sequence
depends only on the start and on the outcomes of its own points, so any number of processes
finishing in any order gives the same points and result. Between its points the search assumes the
outcome is monotonic, as the coarse scan of earlier releases did between its integer points.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from itertools import islice

#: Guards: fractions of the edge at which a push must be recovered too (step 4 of the sequence).
GUARDS = (0.25, 0.5, 0.75)


def _key(impulse: float) -> float:
    """One float per impulse, whatever the round-off of the arithmetic that produced it."""
    return round(impulse, 9)


class BracketSearch:
    """One search's sequence of pushes (module docstring) and the outcomes known so far.

    Parameters
    ----------
    start : tuple of float
        The start bracket ``(a, b)``, 0 < a < b (N s).
    tolerance : float
        Width of the final bracket (N s).
    maximum : float
        Largest impulse tried (N s): a search that recovers there ends with ``high = inf``.
    stored_guards : dict, optional
        The guards' outcomes (impulse -> recovered) stored with a start bracket of the same settings:
        taken instead of running the guards when the search ends on that very bracket, both of its
        ends having come out as stored, and every stored guard recovered (``guards_stored``).
    """

    def __init__(
        self,
        start: tuple[float, float],
        tolerance: float,
        maximum: float,
        stored_guards: dict[float, bool] | None = None,
    ) -> None:
        a, b = (_key(min(x, maximum)) for x in start)
        if not (0.0 < a < b or 0.0 < a == b == maximum):
            raise ValueError(f"the start bracket must satisfy 0 < a < b, got {start}")
        self.start, self.tolerance, self.maximum = (a, b), tolerance, maximum
        self.outcomes: dict[float, tuple[bool, str, dict]] = {}
        self.running: set[float] = set()
        self.guard_fell = False  # a guard below the edge fell (known once the sequence has ended)
        self.stored_guards = {_key(g): ok for g, ok in (stored_guards or {}).items()}
        self.guards_stored = False  # the guards' outcomes were the stored ones

    def record(self, impulse: float, ok: bool, reason: str, checks: dict | None = None) -> None:
        """Store the outcome of one push."""
        self.running.discard(impulse)
        self.outcomes[impulse] = (ok, reason, dict(checks or {}))

    def walk(self) -> tuple[list[float], tuple[float, float, str] | None, list[float]]:
        """Follow the sequence through the known outcomes.

        Returns the points of the sequence known so far, the final bracket ``(low, high, fall
        reason)`` once the sequence has ended (None before), and the unknown points most likely
        needed next, the sequence's own next point first.
        """
        path, bracket, wanted = self._edge()
        if bracket is None or not 0.0 < bracket[0]:
            return path, bracket, wanted
        low = bracket[0]
        recovered = 0.0
        guards = [g for g in self.guard_points(low) if g not in path]
        self.guards_stored = self._stored_guards_hold(bracket, guards)
        if self.guards_stored:
            self.guard_fell = False
            return path, bracket, []
        for index, guard in enumerate(guards):
            if guard not in self.outcomes:
                return path, None, guards[index:]
            path.append(guard)
            ok, reason, _ = self.outcomes[guard]
            if not ok:  # a fall below the edge: the outcome is not monotonic; the edge is below this guard
                self.guard_fell = True
                return self._bisect(path, recovered, guard, reason)
            recovered = guard
        self.guard_fell = False
        return path, bracket, []

    def _stored_guards_hold(self, bracket: tuple[float, float, str], guards: list[float]) -> bool:
        """The stored guards stand for these: the search ended on its stored start bracket, whose
        ends both came out as stored, and each of these guards is stored as recovered."""
        return (
            bool(self.stored_guards)
            and (bracket[0], bracket[1]) == self.start
            and all(self.stored_guards.get(guard, False) for guard in guards)
        )

    def guard_points(self, low: float) -> list[float]:
        """The guards of an edge at ``low``: :data:`GUARDS` of it, on the tolerance's grid, ascending."""
        points = {_key(round(fraction * low / self.tolerance) * self.tolerance) for fraction in GUARDS}
        return sorted(point for point in points if 0.0 < point < low)

    def _edge(self) -> tuple[list[float], tuple[float, float, str] | None, list[float]]:
        """Steps 1 to 3 of the sequence (module docstring): the edge before the guards."""
        path: list[float] = []
        a, b = self.start
        if a not in self.outcomes:
            return path, None, [a, b] if b > a else [a]
        path.append(a)
        ok, reason, _ = self.outcomes[a]
        width = b - a
        if ok:
            low, high = a, math.inf
            point = b
            while high == math.inf:  # widen upwards until a fall
                if point <= low:  # recovered at the maximum: the search never fell
                    return path, (low, math.inf, ""), []
                if point not in self.outcomes:
                    return path, None, [point, *islice(self._bisection_candidates(low, point), 2)]
                path.append(point)
                point_ok, point_reason, _ = self.outcomes[point]
                if point_ok:
                    low = point
                    point = _key(min(low + width, self.maximum))
                    width *= 2.0
                else:
                    high, reason = point, point_reason
        else:
            low, high = 0.0, a
            point = _key(max(a - width, 0.0))
            while low == 0.0 and point > 0.0:  # widen downwards until a recovery
                if point not in self.outcomes:
                    return path, None, [point, *islice(self._bisection_candidates(point, high), 2)]
                path.append(point)
                point_ok, point_reason, _ = self.outcomes[point]
                if point_ok:
                    low = point
                else:
                    high, reason, width = point, point_reason, 2.0 * width
                    point = _key(max(high - width, 0.0))
        return self._bisect(path, low, high, reason)

    def _bisect(
        self, path: list[float], low: float, high: float, reason: str
    ) -> tuple[list[float], tuple[float, float, str] | None, list[float]]:
        """Bisection of (low, high) to the tolerance: the last part of :meth:`walk`."""
        while high - low > self.tolerance * (1.0 + 1e-9):
            middle = _key(0.5 * (low + high))
            if not low < middle < high:  # the floats' resolution, below any sensible tolerance
                break
            if middle not in self.outcomes:
                return path, None, list(islice(self._bisection_candidates(low, high), 3))
            path.append(middle)
            ok, middle_reason, _ = self.outcomes[middle]
            if ok:
                low = middle
            else:
                high, reason = middle, middle_reason
        return path, (low, high, reason), []

    def _bisection_candidates(self, low: float, high: float) -> Iterator[float]:
        """Unknown midpoints of the bisection tree of (low, high), level by level; known midpoints
        are passed through to the half they select."""
        level = [(low, high)]
        while level:
            below = []
            for lo, hi in level:
                while hi - lo > self.tolerance * (1.0 + 1e-9) and lo < _key(0.5 * (lo + hi)) < hi:
                    middle = _key(0.5 * (lo + hi))
                    if middle not in self.outcomes:
                        yield middle
                        below += [(lo, middle), (middle, hi)]
                        break
                    if self.outcomes[middle][0]:
                        lo = middle
                    else:
                        hi = middle
            level = below

    @property
    def done(self) -> bool:
        """The sequence has ended."""
        return self.walk()[1] is not None

    def next_points(self, count: int) -> list[float]:
        """Up to ``count`` unknown impulses that are not running, the sequence's own next point first."""
        return [impulse for impulse in self.walk()[2] if impulse not in self.running][:count]

    def needed_now(self) -> float | None:
        """The sequence's own next point (None when it has ended or that point is running)."""
        path, bracket, wanted = self.walk()
        if bracket is not None or not wanted or wanted[0] in self.running:
            return None
        return wanted[0]

    def remaining(self) -> int:
        """An estimate of the runs still to come (for a progress bar's total)."""
        path, bracket, wanted = self.walk()
        if bracket is not None:
            return 0
        a, b = self.start
        guards = 0 if self.stored_guards else len(GUARDS)
        if not path:
            return 2 + guards
        known = [p for p in path if self.outcomes[p][0]]
        low = max(known, default=0.0)
        fallen = [p for p in path if not self.outcomes[p][0]]
        high = min(fallen, default=None)
        if high is None:  # still widening upwards
            return 1 + len(GUARDS) + math.ceil(math.log2(max(2.0 * (b - a), self.tolerance) / self.tolerance))
        bisections = max(0, math.ceil(math.log2(max(high - low, self.tolerance) / self.tolerance)) - 1)
        return 1 + bisections + guards if self._edge()[1] is None else len(wanted)
