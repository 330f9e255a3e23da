"""Where a result came from: the source commit and file digests recorded beside it."""

from __future__ import annotations

import hashlib
import os
import subprocess
from pathlib import Path

__all__ = ["git_commit", "file_sha256", "REPRODUCE_STAGE_ENV", "inside_reproduce_stage"]

REPRODUCE_STAGE_ENV = "PAINT_REPRODUCE_STAGE"
"""Set by ``paint-data reproduce`` for every process of a stage's command: the stage's
directory, which the reproduction owns (it deletes it when the stage's key changes)."""


def git_commit(short: bool = False) -> str | None:
    """The commit of the paint-data checkout this code runs from, or None outside git."""
    try:
        result = subprocess.run(["git", "rev-parse", *(["--short"] if short else []), "HEAD"],
                                capture_output=True, text=True,
                                cwd=Path(__file__).resolve().parent, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return result.stdout.strip() or None


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of the file at ``path``, as hex, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def inside_reproduce_stage(path: str | Path) -> bool:
    """Whether ``path`` lies in the directory of the ``paint-data reproduce`` stage this
    process runs for (:data:`REPRODUCE_STAGE_ENV`); False outside a reproduction."""
    stage = os.environ.get(REPRODUCE_STAGE_ENV)
    return bool(stage) and Path(path).resolve().is_relative_to(Path(stage).resolve())
