"""The run directory: what may become one (never replacing anything that is not a run), and the
versions a run records in its config.json."""

from __future__ import annotations

import functools
import hashlib
import importlib
import platform
import shutil
from pathlib import Path

import numpy as np
import warp as wp

from gpdwarp.core.params import ParameterError
from gpdwarp.core.version import VERSION


# the packages whose source makes a run's numbers (render/ draws them only)
PHYSICS_PACKAGES = ("gpdwarp", "gpdwarp.kernels", "gpdwarp.scenarios")


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """SHA-256 of the Python source of PHYSICS_PACKAGES (every .py file, by its path under its package):
    two runs with the same parameters and the same fingerprint ran the same code, so a sweep may reuse one
    for the other (gpdwarp/studies/cases.py completed_summary); a changed default or kernel changes it."""
    h = hashlib.sha256()
    for name in PHYSICS_PACKAGES:
        root = Path(importlib.import_module(name).__path__[0])
        for f in sorted(root.rglob("*.py")):
            if name == "gpdwarp" and f.relative_to(root).parts[0] in ("kernels", "scenarios", "render"):
                continue  # an installed layout may nest them; they are hashed under their own names
            h.update(f"{name}/{f.relative_to(root).as_posix()}\n".encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def versions() -> dict:
    return {
        "gpdwarp": VERSION,
        "code": code_fingerprint(),
        "warp": wp.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def check_run_dir(out: Path, force: bool) -> Path:
    """ParameterError unless `out` may become a run directory; changes nothing on disk."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out '{out}' exists and is not a directory")
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise ParameterError(
                f"run directory '{out}' exists and is not empty; choose another --out or pass --force to replace it"
            )
        if not (out / "config.json").is_file():
            raise ParameterError(
                f"'{out}' is not empty and holds no config.json: it is not a gpdwarp run directory, "
                "and --force replaces only those; choose another --out"
            )
    return out


def prepare_run_dir(out: Path, force: bool) -> Path:
    out = check_run_dir(out, force)
    if out.is_dir() and any(out.iterdir()):
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    return out
