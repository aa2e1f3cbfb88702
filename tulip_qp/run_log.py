"""The record of one simulated push: :class:`RunLog` (arrays per control step, ``.npz``) and its :class:`Outcome`.

Frames and units as in :mod:`tulip_qp.simulation`: SI, x forward, z up; with
a free foot, horizontal positions are relative to the foot's x.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Outcome:
    """Result of a run: ``recovered``, ``fell`` (a fall criterion was met, not just slow), a one-line reason."""

    recovered: bool
    reason: str
    time: float
    fell: bool = False


#: Log fields of the foot (width per step); zeros in logs of older versions.
FOOT_FIELDS = {"foot_q": 3, "foot_v": 3, "contact_forces": 4, "sole_height": 2}


@dataclass
class RunLog:
    """Everything a run recorded, one row per control step (SI units, foot frame).

    Arrays: ``t``; ``q``, ``v`` (rad, rad/s); ``tau_command`` (controller
    output) and ``tau_applied`` (after effort and CoP saturation) (N m);
    ``wrench`` [F_x, F_z, M_y] ground reaction (N, N m); ``com`` [x, z] and
    ``com_velocity`` [x, z]; ``icp``, ``cop``, ``cop_desired`` (m);
    ``push_force`` (N); ``push_point`` [x, z] (m); ``mode`` (index into
    :data:`tulip_qp.controllers.base.MODES`); flags ``ankle_saturated``,
    ``torque_saturated``, ``lift_off``, ``slipping``, ``solver_failed``.
    The foot: ``foot_q`` [x, z, pitch] and ``foot_v`` (m, rad; zeros on the
    fixed foot), ``contact_forces`` [f_x, f_z] of heel then toe (N), and
    ``sole_height`` of heel and toe above the ground (m; > 0: lifted, < 0: the
    compliant ground's sinking). With a free foot, ``com``, ``icp``, ``cop``,
    ``cop_desired`` and ``push_point`` x are relative to the foot's x, as the
    thesis measures them from the ankle. ``active``: per step the bit mask of the
    controller's constraints that were active (names in ``meta["constraint_names"]``,
    :mod:`tulip_qp.explain.active_constraints`; zeros in logs of older versions). ``plan_q``:
    a planning controller's joint configuration 0.2 s ahead in its current plan (rad;
    NaN without a plan, and in logs of older versions). ``cop_excess``: on the fixed
    foot, how far (m) the CoP at the end of the step's substeps lay beyond a sole edge
    (:class:`tulip_qp.plants.base.StepReport`; zeros in logs of older versions).
    ``edge_force_min``: heel's and toe's least normal force over the step's substeps (N;
    where the plant reports only the step's start, its ``contact_forces``). ``meta``
    holds model, controller, push, configuration and outcome.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau_command: np.ndarray
    tau_applied: np.ndarray
    wrench: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    icp: np.ndarray
    cop: np.ndarray
    cop_desired: np.ndarray
    push_force: np.ndarray
    push_point: np.ndarray
    mode: np.ndarray
    ankle_saturated: np.ndarray
    torque_saturated: np.ndarray
    lift_off: np.ndarray
    slipping: np.ndarray
    solver_failed: np.ndarray
    foot_q: np.ndarray
    foot_v: np.ndarray
    contact_forces: np.ndarray
    sole_height: np.ndarray
    active: np.ndarray
    plan_q: np.ndarray
    cop_excess: np.ndarray
    edge_force_min: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def outcome(self) -> Outcome:
        """The run's outcome."""
        return Outcome(**self.meta["outcome"])

    def summary(self) -> dict:
        """Counts and extremes for printing or JSON."""
        return {
            "model": self.meta["model"],
            "controller": self.meta["controller"],
            "impulse_Ns": self.meta["push"]["impulse"],
            "recovered": self.meta["outcome"]["recovered"],
            "reason": self.meta["outcome"]["reason"],
            "steps": int(len(self.t)),
            "ankle_saturated_steps": int(self.ankle_saturated.sum()),
            "torque_saturated_steps": int(self.torque_saturated.sum()),
            "lift_off_steps": int(self.lift_off.sum()),
            "slipping_steps": int(self.slipping.sum()),
            "solver_failed_steps": int(self.solver_failed.sum()),
            "max_icp_m": float(np.nanmax(self.icp)),
            "max_foot_pitch_rad": float(np.max(np.abs(self.foot_q[:, 2]))),
            "max_sole_lift_m": float(max(0.0, np.max(self.sole_height))),
            "hip_range_rad": [
                float(self.q[:, self.meta["hip_index"]].min()),
                float(self.q[:, self.meta["hip_index"]].max()),
            ],
        }

    def save(self, path: str | Path) -> Path:
        """Write the log to an ``.npz`` file (metadata as JSON)."""
        path = Path(path)
        arrays = {name: value for name, value in self.__dict__.items() if name != "meta"}
        np.savez_compressed(path, meta=json.dumps(self.meta), **arrays)
        return path if path.suffix == ".npz" else path.with_suffix(path.suffix + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> RunLog:
        """Read a log written by :meth:`save`; raises ``ValueError`` naming the file if it is not one."""
        try:
            with np.load(path, allow_pickle=False) as archive:
                fields = {name: archive[name] for name in archive.files if name != "meta"}
                meta = json.loads(str(archive["meta"]))
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as error:  # absent, empty, truncated
            raise ValueError(f"{path}: not a tulip_qp run log ({error or type(error).__name__})") from error
        steps = len(fields.get("t", ()))
        for name, width in FOOT_FIELDS.items():  # logs written before the foot-contact mode
            fields.setdefault(name, np.zeros((steps, width)))
        fields.setdefault("active", np.zeros(steps, dtype=np.int64))  # logs written before the active sets
        fields.setdefault("cop_excess", np.zeros(steps))  # logs written before the end-of-substep check
        fields.setdefault("edge_force_min", np.asarray(fields.get("contact_forces", np.zeros((steps, 4))))[:, 1::2])
        fields.setdefault("plan_q", np.full(np.shape(fields.get("q", np.zeros((steps, 0)))), np.nan))
        missing = set(cls.__dataclass_fields__) - set(fields) - {"meta"}
        if missing:
            raise ValueError(f"{path}: run log lacks {sorted(missing)}")
        return cls(meta=meta, **fields)


def empty_log(steps: int, nq: int) -> dict:
    """Zeroed arrays of a run of ``steps`` control steps and ``nq`` joints, one per :class:`RunLog` field."""
    vector = (steps, nq)
    log = {
        "t": np.zeros(steps),
        "q": np.zeros(vector),
        "v": np.zeros(vector),
        "tau_command": np.zeros(vector),
        "tau_applied": np.zeros(vector),
        "wrench": np.zeros((steps, 3)),
        "com": np.zeros((steps, 2)),
        "com_velocity": np.zeros((steps, 2)),
        "icp": np.zeros(steps),
        "cop": np.zeros(steps),
        "cop_desired": np.zeros(steps),
        "push_force": np.zeros(steps),
        "push_point": np.zeros((steps, 2)),
        "mode": np.zeros(steps, dtype=np.int8),
        "ankle_saturated": np.zeros(steps, dtype=bool),
        "torque_saturated": np.zeros(steps, dtype=bool),
        "lift_off": np.zeros(steps, dtype=bool),
        "slipping": np.zeros(steps, dtype=bool),
        "solver_failed": np.zeros(steps, dtype=bool),
        "active": np.zeros(steps, dtype=np.int64),
        "plan_q": np.full(vector, np.nan),
        "cop_excess": np.zeros(steps),
        "edge_force_min": np.zeros((steps, 2)),
    }
    log.update({name: np.zeros((steps, width)) for name, width in FOOT_FIELDS.items()})
    return log
