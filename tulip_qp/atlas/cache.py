"""The atlas's disk cache: one JSON file per finished search, keyed by its settings and its URDF's hash.

``DIR/cache/<key>.json`` holds the job's settings, its result and the seconds it took. The key is
the SHA-256 of the settings (:class:`~tulip_qp.atlas.grid.AtlasJob`, which include the URDF file's
SHA-256) and of :data:`CACHE_FORMAT`: another setting, or a URDF edited by one byte, is another key,
so an old entry is never taken for a new job. Files are written whole (a temporary file renamed
over the target), so an atlas interrupted at any moment leaves only complete entries. Only
searches that finished are stored: a failed or timed-out job runs again on the next run.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict
from pathlib import Path

from tulip_qp.atlas.grid import AtlasJob

#: Version of the entries' layout and of what a job computes; bump it to invalidate every entry.
CACHE_FORMAT = 2


def job_key(job: AtlasJob) -> str:
    """24 hex digits of the SHA-256 of the job's settings (canonical JSON) and :data:`CACHE_FORMAT`."""
    text = json.dumps({"format": CACHE_FORMAT, **asdict(job)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def cache_file(directory: str | Path, job: AtlasJob) -> Path:
    """The entry of ``job`` in ``directory``."""
    return Path(directory) / f"{job_key(job)}.json"


def load_entry(directory: str | Path, job: AtlasJob) -> dict | None:
    """The stored ``{"result": ..., "compute_s": ...}`` of ``job``, or None if there is none.

    An unreadable entry, or one whose settings are not the job's, counts as none (it is recomputed
    and overwritten).
    """
    path = cache_file(directory, job)
    try:
        entry = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(entry, dict) or entry.get("settings") != json.loads(json.dumps(asdict(job))):
        return None
    return entry


def store_entry(directory: str | Path, job: AtlasJob, result: dict, compute_s: float) -> Path:
    """Write the entry of a finished search (``result``: the :class:`~tulip_qp.sweep.SweepResult` as a dict)."""
    path = cache_file(directory, job)
    path.parent.mkdir(parents=True, exist_ok=True)
    entry = {"key": job_key(job), "settings": asdict(job), "result": result, "compute_s": compute_s}
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    temporary.write_text(json.dumps(entry, indent=1, sort_keys=True) + "\n")
    os.replace(temporary, path)
    return path
