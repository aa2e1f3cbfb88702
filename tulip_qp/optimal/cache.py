"""Disk cache of computed bounds, keyed by the URDF file's hash and the push settings (no CasADi needed).

``tulip-qp bound`` stores every bound it computes as ``<urdf stem>_<hip>_<urdf hash>_<settings hash>.json``
(and the optimal trajectory as ``.npz`` beside it) in :data:`BOUNDS_DIR`, the repository's
``results/bounds``. Reading a bound back is a file read: the main job prints "% of the limit"
without CasADi. A URDF edited by one byte, or another push, is another key: the old entry is never
taken for the new one.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from tulip_qp.model import resolve_urdf
from tulip_qp.optimal.settings import HIP_MODES, BoundSettings
from tulip_qp.optimal.trajectory import Trajectory
from tulip_qp.push import DEFAULT_SIGMA

#: Where ``tulip-qp bound`` stores bounds: ``results/bounds`` of the repository.
BOUNDS_DIR = Path(__file__).resolve().parents[2] / "results" / "bounds"
#: Controllers that hold the hip still (the ankle strategy): compared with the hip-locked bound.
HIP_LOCKED_CONTROLLERS = ("vmc-ankle", "qp-ankle", "mpc-ankle")


class BoundNotCachedError(LookupError):
    """No stored bound for these settings; the message names the command that computes it."""


def cache_key(settings: BoundSettings) -> str:
    """``<urdf stem>_<hip>_<sha256 of the URDF, 16 hex>_<sha256 of the push settings, 8 hex>``."""
    path = resolve_urdf(settings.model)
    urdf = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    push = hashlib.sha256(json.dumps(settings.push_key(), sort_keys=True).encode()).hexdigest()[:8]
    return f"{path.stem}_{settings.hip}_{urdf}_{push}"


def cache_path(settings: BoundSettings, directory: Path | None = None) -> Path:
    """The JSON file of these settings' bound in ``directory`` (default :data:`BOUNDS_DIR`)."""
    return Path(directory or BOUNDS_DIR) / f"{cache_key(settings)}.json"


def store_bound(record: dict, trajectory: Trajectory, settings: BoundSettings, directory: Path | None = None) -> Path:
    """Write a bound's JSON record and its optimal trajectory (``.npz``); returns the JSON path."""
    path = cache_path(settings, directory)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"cache_key": cache_key(settings), **record}, indent=2) + "\n")
    arrays = {name: getattr(trajectory, name) for name in ("t", "q", "v", "tau", "stop", "wrench", "com", "cop")}
    np.savez_compressed(path.with_suffix(".npz"), impulse=trajectory.impulse, **arrays)
    return path


def load_bound(settings: BoundSettings, directory: Path | None = None) -> dict:
    """The stored record of these settings (``bound_Ns``, ``certified_Ns``, ``grid``, ...).

    Raises
    ------
    BoundNotCachedError
        If it was never computed; the message gives the ``tulip-qp bound`` command.
    """
    path = cache_path(settings, directory)
    if not path.is_file():
        frame = "" if settings.push_frame == "push" else f" --push-frame {settings.push_frame}"
        sigma = "" if settings.sigma == DEFAULT_SIGMA else f" --sigma {settings.sigma}"
        direction = "" if settings.direction == 1 else " --direction backward"
        raise BoundNotCachedError(
            f"no stored bound for {settings.model} (hip {settings.hip}) with these push settings in {path.parent}: "
            f"run tulip-qp bound --model {settings.model} --hip {settings.hip}{frame}{sigma}{direction}"
        )
    return json.loads(path.read_text())


def store_reaction(settings: BoundSettings, reaction: dict, directory: Path | None = None) -> Path:
    """Add to the stored bound of ``settings`` its re-solve with the torques freed later (``reaction``:
    ``force_N``, the push's force at that instant, ``free_time_s`` and ``bound_Ns``;
    ``examples/reaction_bound.py``); returns the JSON path."""
    record = load_bound(settings, directory)
    record["reaction"] = reaction
    path = cache_path(settings, directory)
    path.write_text(json.dumps(record, indent=2) + "\n")
    return path


def load_trajectory(settings: BoundSettings, directory: Path | None = None) -> Trajectory:
    """The stored optimal trajectory of these settings (for overlays on phase portraits and time plots)."""
    load_bound(settings, directory)
    with np.load(cache_path(settings, directory).with_suffix(".npz")) as data:
        arrays = {name: data[name] for name in ("t", "q", "v", "tau", "stop", "wrench", "com", "cop")}
        return Trajectory(impulse=float(data["impulse"]), **arrays)


def limit_bounds(
    model: str,
    push_frame: str = "push",
    sigma: float = DEFAULT_SIGMA,
    direction: int = 1,
    directory: Path | None = None,
) -> dict[str, dict]:
    """The stored hip-free and hip-locked bounds of a model: ``{"free": record, "locked": record}``.

    Each record holds ``bound_Ns`` (grid-converged) and ``certified_Ns`` (replayed in the simulator).
    Raises :class:`BoundNotCachedError` (naming the command) for a bound never computed.
    """
    return {
        hip: load_bound(
            BoundSettings(model=model, hip=hip, push_frame=push_frame, sigma=sigma, direction=direction), directory
        )
        for hip in HIP_MODES
    }


def hip_mode(controller: str) -> str:
    """``"locked"`` for a controller that holds the hip (the ankle strategy), else ``"free"``."""
    return "locked" if controller in HIP_LOCKED_CONTROLLERS else "free"


def percent_of_limit(controller: str, impulse: float, bounds: dict[str, dict]) -> float:
    """A controller's largest impulse as a percentage of its bound (hip-locked ones: the locked bound)."""
    return 100.0 * impulse / bounds[hip_mode(controller)]["bound_Ns"]
