"""Which constraints were active when, and which of them bound a largest-push limit.

One vocabulary for every controller (names of the QP's rows, of the VMC's saturations, of the
plan's rows): ``cop at toe`` / ``cop at heel`` (the CoP at the sole's edge: the other edge's normal
force at its minimum), ``normal force`` (F_z at its minimum), ``friction heel`` / ``friction toe``
(|f_x| = mu' f_z at that edge), ``<joint> torque max`` / ``min`` (the joint at its effort),
``<joint> range upper`` / ``lower`` (the joint's acceleration at its range-and-viability bound:
braking so as not to pass that end of its range, :mod:`tulip_qp.qp.constraints.joint_limits`) and
``<joint> stop`` (the joint held on its mechanical stop).

A controller declares its names once (``constraint_names``) and reports each step which of them
are active as a bit mask (``ControllerStatus.active``, bit i for name i); the run log keeps the
mask per step (:class:`tulip_qp.run_log.RunLog` ``active``). :func:`intervals` turns a run's masks
into time intervals per name, and :func:`limited_by` compares the first fallen run of a search with
its last recovered one: the constraints that were active longer when the robot fell are what bound
the limit. The QP's active set is DAQP's working set at the solution (Arnstroem, Bemporad &
Axehill 2022), or the rows at their bounds for the other backends.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Gaps (s) up to which two activity intervals of one constraint count as one.
MERGE_GAP = 0.005
#: A constraint bound the limit if it was active this much longer (s) in the fallen run.
LONGER_BY = 0.005
#: Most constraints reported per limit.
MOST = 3


@njit(cache=True)
def active_mask(active: np.ndarray, lower_label: np.ndarray, upper_label: np.ndarray) -> int:
    """Bit mask of the labels of the active rows: ``active`` +1 (upper side), -1 (lower side), 0 (free),
    per row; ``lower_label`` / ``upper_label`` the bit of each row's side, -1 for none."""
    mask = 0
    for row in range(active.size):
        if active[row] > 0 and upper_label[row] >= 0:
            mask |= 1 << upper_label[row]
        elif active[row] < 0 and lower_label[row] >= 0:
            mask |= 1 << lower_label[row]
    return mask


def label_bits(labels: list[tuple[str, str]], names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Per row, the bit of its (lower, upper) label in ``names`` (-1 for ``""``)."""
    index = {name: bit for bit, name in enumerate(names)}
    lower = np.array([index.get(low, -1) if low else -1 for low, _ in labels], dtype=np.int64)
    upper = np.array([index.get(up, -1) if up else -1 for _, up in labels], dtype=np.int64)
    return lower, upper


def names_of(labels: list[tuple[str, str]]) -> tuple[str, ...]:
    """The distinct non-empty labels in order of first appearance (at most 63: one int64 mask)."""
    names = tuple(dict.fromkeys(label for pair in labels for label in pair if label))
    if len(names) > 63:
        raise ValueError(f"at most 63 named constraints fit a step's mask, got {len(names)}")
    return names


def intervals(t: np.ndarray, masks: np.ndarray, names: list[str] | tuple[str, ...]) -> dict[str, list[list[float]]]:
    """Per name, the ``[t_start, t_end]`` (s) over which it was active, gaps <= :data:`MERGE_GAP` merged.

    ``t`` and ``masks`` are a run log's times and ``active`` masks; an interval ends one step after
    its last active step.
    """
    t = np.asarray(t, dtype=float)
    masks = np.asarray(masks, dtype=np.int64)
    step = float(t[1] - t[0]) if len(t) > 1 else 1e-3
    result = {}
    for bit, name in enumerate(names):
        steps = np.flatnonzero((masks >> bit) & 1)
        if steps.size == 0:
            continue
        spans: list[list[float]] = []
        for k in steps.tolist():
            start, end = float(t[k]), float(t[k]) + step
            if spans and start - spans[-1][1] <= MERGE_GAP + 1e-9:
                spans[-1][1] = end
            else:
                spans.append([start, end])
        result[name] = [[round(a, 4), round(b, 4)] for a, b in spans]
    return result


def active_time(spans: list[list[float]], until: float = math.inf) -> float:
    """Total length (s) of intervals, up to time ``until`` (s)."""
    return sum(max(0.0, min(end, until) - start) for start, end in spans)


def limited_by(
    fallen: dict[str, list[list[float]]], recovered: dict[str, list[list[float]]] | None, window: float = math.inf
) -> list[dict]:
    """The constraints that bound a limit: active at least :data:`LONGER_BY` longer in the first fallen run
    (``fallen``, :func:`intervals` of its log) than in the last recovered one (``recovered``; None if no
    push was recovered), both counted up to ``window`` (s; the shorter run's end, so that a constraint
    active all along does not count for the longer run), at most :data:`MOST`, the longest first; where
    none is, the fallen run's longest active constraints. Ranked by how much longer they were active
    in the fallen run; each is ``{constraint, t_start_s, t_end_s, active_s}``: its first start, its
    last end and its total active time in the fallen run.
    """
    recovered = recovered or {}
    excess = {
        name: active_time(spans, window) - active_time(recovered.get(name, []), window)
        for name, spans in fallen.items()
    }
    longer = {name: value for name, value in excess.items() if value >= LONGER_BY}
    chosen = longer or {name: active_time(spans) for name, spans in fallen.items()}
    ranked = sorted(chosen, key=lambda name: (-chosen[name], name))[:MOST]
    return [
        {
            "constraint": name,
            "t_start_s": fallen[name][0][0],
            "t_end_s": fallen[name][-1][1],
            "active_s": round(active_time(fallen[name]), 4),
        }
        for name in ranked
    ]


def describe(entries: list[dict], most: int = 2) -> str:
    """``"ankle_pitch torque max 0.06-0.31 s, hip_pitch range lower 0.78-0.92 s"``: the first ``most``."""
    if not entries:
        return "-"
    return ", ".join(
        f"{entry['constraint']} {entry['t_start_s']:.2f}-{entry['t_end_s']:.2f} s" for entry in entries[:most]
    )
