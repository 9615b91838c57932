"""The run directory: what may become one (never replacing anything that is not a run), and the
versions a run records in its config.json."""

from __future__ import annotations

import platform
import shutil
from pathlib import Path

import numpy as np
import warp as wp

from gpdwarp.core.params import ParameterError
from gpdwarp.core.version import VERSION


def versions() -> dict:
    return {
        "gpdwarp": VERSION,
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
