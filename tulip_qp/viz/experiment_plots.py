"""Figures of the experiment-grade runs in the style of the thesis's chapter 9.

- :func:`disturbance_set_figure`: disturbance force, ICP, CoM position and velocity and CoP
  against time for a set of rod hits of rising size (Figs. 9-2 and 9-4), the foot's edges dashed;
- :func:`lunge_figure`: CoP, desired CoP, CoM and ICP of one run with the lunge shaded
  (Fig. 9-6(a)).

Positions along x relative to the ankle (the foot frame), as the thesis plots them. The CoP is
the true one from the ground wrench; the thesis's own CoP was tau_a / (m g) (eq. 9-1).
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from tulip_qp.controllers.base import MODES  # noqa: E402
from tulip_qp.run_log import RunLog  # noqa: E402
from tulip_qp.viz.plots import EDGE_STYLE  # noqa: E402

LUNGE = MODES.index("lunge")


def _label(log: RunLog) -> str:
    impulse = float(log.meta["push"].get("impulse", np.nan))
    outcome = "recovered" if log.meta["outcome"]["recovered"] else "fell"
    return f"{impulse:.2f} N s ({outcome})"


def disturbance_set_figure(logs: Sequence[RunLog], title: str) -> Figure:
    """Five panels (a)-(e) as Figs. 9-2 / 9-4: force, ICP, CoM, CoM velocity, CoP; one line per run."""
    if not logs:
        raise ValueError("no run logs to plot")
    panels = (
        ("(a) disturbance force", "F_d (N)", lambda log: log.push_force),
        ("(b) ICP", "x_ICP (m)", lambda log: log.icp),
        ("(c) CoM position", "x_G (m)", lambda log: log.com[:, 0]),
        ("(d) CoM velocity", "xdot_G (m/s)", lambda log: log.com_velocity[:, 0]),
        ("(e) CoP", "x_CoP (m)", lambda log: log.cop),
    )
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(logs)))
    figure, axes = plt.subplots(len(panels), 1, figsize=(8, 11), sharex=True)
    for ax, (name, ylabel, signal) in zip(axes, panels, strict=True):
        for log, colour in zip(logs, colours, strict=True):
            ax.plot(log.t, signal(log), color=colour, label=_label(log))
        if name[1] in "bce":
            ax.axhline(float(logs[0].meta["toe_x"]), **EDGE_STYLE, label="toe")
        ax.set_ylabel(ylabel)
        ax.set_title(name, fontsize=10)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, min(2.0, max(float(log.t[-1]) for log in logs)))
    figure.suptitle(title, fontsize=11)
    figure.tight_layout()
    return figure


def lunge_figure(log: RunLog, title: str) -> Figure:
    """CoP, desired CoP, CoM and ICP (m) against time, the lunge shaded (Fig. 9-6(a))."""
    figure, ax = plt.subplots(figsize=(8, 4))
    ax.plot(log.t, log.cop, label="CoP")
    ax.plot(log.t, log.cop_desired, label="desired CoP")
    ax.plot(log.t, log.com[:, 0], label="CoM")
    ax.plot(log.t, log.icp, label="ICP")
    ax.axhline(float(log.meta["toe_x"]), **EDGE_STYLE, label="toe")
    lunging = log.mode == LUNGE
    if lunging.any():
        ax.fill_between(log.t, 0, 1, where=lunging, color="tab:blue", alpha=0.15, transform=ax.get_xaxis_transform())
    ax.set_xlim(0.0, min(1.0, float(log.t[-1])))
    ax.set_xlabel("t (s)")
    ax.set_ylabel("x (m)")
    ax.set_title(f"{title}: {_label(log)}; shaded: lunge", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    figure.tight_layout()
    return figure
