"""Figures of thesis chapter 5: the LIPM/LIPFM capture regions (5-2, 5-8) and push responses (5-9).

Drawn from :mod:`tulip_qp.simple_models`; world frame = foot frame, SI units.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tulip_qp.push import DEFAULT_SIGMA
from tulip_qp.simple_models import (
    FALL_ANGLE,
    SETTLE_TIME,
    SimpleModelParams,
    lipfm_band,
    lipfm_margin,
    lipm_band,
    simulate_batch,
)

_GREEN, _GREY, _RED = "#b9e4b0", "#cfcfcf", "#f4c0bd"


def _band_patch(ax, params: SimpleModelParams, low: float, high: float, colour: str, x_range, zorder: float) -> None:
    """Fill the state-space band low < x + xdot / omega_0 < high."""
    x = np.linspace(*x_range, 200)
    ax.fill_between(x, params.omega * (low - x), params.omega * (high - x), color=colour, zorder=zorder, lw=0)


def plot_regions(ax, params: SimpleModelParams, flywheel: bool, x_range=(-0.15, 0.25), v_range=(-0.8, 0.8)) -> None:
    """Draw the LIPM band (figure 5-2) and, with ``flywheel``, the LIPFM band (figure 5-8) on ``ax``.

    Horizontal axis x_G (m), vertical xdot_G (m/s); green: ankle strategy, grey:
    hip-ankle strategy only, red: a fall; the red cross is the desired ICP.
    """
    ax.set_facecolor(_RED)
    heel, toe = lipm_band(params)
    x = np.linspace(*x_range, 200)
    if flywheel:
        low, high = lipfm_band(params)
        _band_patch(ax, params, low, high, _GREY, x_range, 0)
        for edge in (low, high):
            ax.plot(x, params.omega * (edge - x), "k:", lw=1.2)
    _band_patch(ax, params, heel, toe, _GREEN, x_range, 1)
    for edge in (heel, toe):
        ax.plot(x, params.omega * (edge - x), "k--", lw=1.0)
    ax.plot(params.icp_desired, 0.0, "rx", ms=9, mew=2, zorder=5)
    ax.set_xlim(*x_range)
    ax.set_ylim(*v_range)
    ax.set_xlabel(r"CoM position $x_G$ [m]")
    ax.set_ylabel(r"CoM velocity $\dot{x}_G$ [m/s]")


def plot_grid_trajectories(
    ax, params: SimpleModelParams, model: str, com_x0, com_velocity0, settle_time: float = SETTLE_TIME
) -> np.ndarray:
    """Simulate ``model`` from every initial state of the grid and draw the CoM phase portraits.

    Blue: recovered, red: fell or not settled (criterion in the module
    docstring, with horizon ``settle_time``). Returns the recovered flags.
    """
    x0, v0 = np.meshgrid(np.asarray(com_x0, float), np.asarray(com_velocity0, float))
    out = simulate_batch(params, model, x0.ravel(), v0.ravel(), settle_time=settle_time, record=True)
    edge = params.com_height * math.sin(FALL_ANGLE) - 1e-9
    for j, ok in enumerate(out["recovered"]):
        x, v = out["com_x"][:, j], out["com_velocity_x"][:, j]
        fallen = np.flatnonzero(np.abs(x) >= edge)
        stop = fallen[0] + 1 if fallen.size else x.size
        ax.plot(x[:stop], v[:stop], color="tab:blue" if ok else "tab:red", lw=0.8, zorder=3)
        ax.plot(x[0], v[0], "o", color="tab:blue" if ok else "tab:red", ms=2.5, zorder=4)
    return out["recovered"]


def _save(fig, out: Path, name: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.{ext}" for ext in ("png", "pdf")]
    for path in paths:
        fig.savefig(path, dpi=150, bbox_inches="tight")
    return paths


def plot_push_responses(ax, params: SimpleModelParams, model: str, impulses, sigma: float = DEFAULT_SIGMA) -> None:
    """Phase portraits of forward pushes of the given impulses (N s) from rest (figures 5-5, 5-11)."""
    impulses = np.asarray(impulses, dtype=float)
    out = simulate_batch(params, model, params.icp_desired, 0.0, impulses, sigma, record=True)
    edge = params.com_height * math.sin(FALL_ANGLE) - 1e-9
    for j, (ok, impulse) in enumerate(zip(out["recovered"], impulses, strict=True)):
        x, v = out["com_x"][:, j], out["com_velocity_x"][:, j]
        fallen = np.flatnonzero(np.abs(x) >= edge)
        stop = fallen[0] + 1 if fallen.size else x.size
        ax.plot(
            x[:stop],
            v[:stop],
            color="tab:blue" if ok else "tab:red",
            lw=1.0,
            zorder=3,
            label=f"{impulse:.2f} N s ({'recovered' if ok else 'fell'})",
        )
    ax.legend(fontsize=7, loc="lower left")


def write_figures(
    params: SimpleModelParams,
    out: str | Path,
    grid: int = 9,
    limits: tuple[float, float] | None = None,
    sigma: float = DEFAULT_SIGMA,
) -> list[Path]:
    """Write figures 5-2 (LIPM band), 5-8 (LIPFM band) and 5-9 (bands plus IPM / IPFM phase portraits).

    With ``limits`` (largest IPM and IPFM impulses, N s) also the push responses
    of figures 5-5 and 5-11 (pushes up to the limit and 2 % beyond, width ``sigma``).
    PNG and PDF in ``out``; returns the paths written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    paths = []
    margin, t_max = lipfm_margin(params)
    for name, flywheel, title in (
        ("fig5-2_lipm_band", False, "LIPM: ankle strategy region (eq. 5-7)"),
        (
            "fig5-8_lipfm_band",
            True,
            f"LIPFM: hip-ankle region (eq. 5-15), P = {margin * 1e3:.1f} mm, T_max = {t_max:.3f} s",
        ),
    ):
        fig, ax = plt.subplots(figsize=(6, 4.5))
        plot_regions(ax, params, flywheel)
        ax.set_title(title, fontsize=9)
        paths += _save(fig, out, name)
        plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
    x0 = np.linspace(-0.12, 0.22, grid)
    v0 = np.linspace(-0.6, 0.6, grid)
    for ax, model, flywheel in ((axes[0], "ipm", False), (axes[1], "ipfm", True)):
        plot_regions(ax, params, flywheel)
        plot_grid_trajectories(ax, params, model, x0, v0)
        ax.set_title(f"{model.upper()} from a grid of initial states (blue: recovered, red: fell)", fontsize=9)
    axes[1].set_ylabel("")
    paths += _save(fig, out, "fig5-9_phase_portraits")
    plt.close(fig)
    if limits is not None:
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
        for ax, model, flywheel, limit in ((axes[0], "ipm", False, limits[0]), (axes[1], "ipfm", True, limits[1])):
            plot_regions(ax, params, flywheel, v_range=(-0.4, 0.6))
            plot_push_responses(
                ax, params, model, [0.25 * limit, 0.5 * limit, 0.75 * limit, limit, 1.02 * limit], sigma
            )
            ax.set_title(
                f"{model.upper()}: pushes at the CoM, sigma = {sigma:.4f} s; limit {limit:.2f} N s", fontsize=9
            )
        axes[1].set_ylabel("")
        paths += _save(fig, out, "fig5-5_5-11_push_responses")
        plt.close(fig)
    return paths
