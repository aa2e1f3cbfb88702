"""The atlas's ``--bound`` columns: each job's physical limit, read from ``tulip-qp bound``'s store.

The bound of a push (:mod:`tulip_qp.optimal`) is the largest impulse some torque history within
the robot's limits survives on the fixed foot, with the hip free (compared with the hip-ankle
controllers) or locked (the ankle strategy: ``vmc-ankle``, ``qp-ankle``). Computing one is a
trajectory optimisation (CasADi); the atlas only reads bounds already stored by ``tulip-qp bound``
(:func:`tulip_qp.optimal.cache.load_bound`) and, for one not stored, names the command that
computes it in ``bound_note``.
"""

from __future__ import annotations

from pathlib import Path

from tulip_qp.optimal.cache import BoundNotCachedError, hip_mode, load_bound
from tulip_qp.optimal.settings import BoundSettings


def bound_push_frame(point: str | float) -> str:
    """The ``--push-frame`` value of ``tulip-qp bound`` for a push point (a height as the shortest decimal)."""
    return repr(point) if isinstance(point, float) else point


def bound_columns(records: list[dict], directory: str | Path | None = None) -> list[dict]:
    """``bound_hip``, ``bound_Ns``, ``certified_bound_Ns``, ``percent_of_bound`` and ``bound_note`` of each record.

    Parameters
    ----------
    records
        :attr:`tulip_qp.atlas.run.AtlasRun.records`.
    directory
        The bound store (default: :data:`tulip_qp.optimal.cache.BOUNDS_DIR`).
    """
    columns = []
    for record in records:
        job = record["job"]
        settings = BoundSettings(
            model=job.model,
            hip=hip_mode(job.controller),
            push_frame=bound_push_frame(job.push_point),
            sigma=job.sigma,
            direction=job.direction,
        )
        entry = {
            "bound_hip": settings.hip,
            "bound_Ns": None,
            "certified_bound_Ns": None,
            "percent_of_bound": None,
            "bound_note": "",
        }
        try:
            stored = load_bound(settings, None if directory is None else Path(directory))
        except BoundNotCachedError as error:
            entry["bound_note"] = str(error)
            columns.append(entry)
            continue
        entry["bound_Ns"] = stored["bound_Ns"]
        entry["certified_bound_Ns"] = stored.get("certified_Ns")
        if job.contact != "fixed":
            entry["bound_note"] = "the bound is the fixed foot's"
        if record["status"] == "ok":
            entry["percent_of_bound"] = round(100.0 * record["result"]["max_impulse_Ns"] / stored["bound_Ns"], 2)
        columns.append(entry)
    return columns
