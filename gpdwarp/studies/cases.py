"""The paper's studies as lists of ucs cases, the names of their runs, and the test of whether a run
directory already holds a complete run of a case (shared by gpdwarp/studies/study.py and sweep.py)."""

from __future__ import annotations

import json
from pathlib import Path

from gpdwarp.run.rundir import code_fingerprint

STRAIN_RATE_SPEEDS = (0.06, 0.4, 2.0, 4.0, 8.0, 10.0, 20.0, 30.0, 40.0)

STUDIES = {
    "ucs-strain-rate": {
        "description": "omega 20, platen speeds 0.06 to 40 m/s (paper samples 1 and 4-11, Table 4)",
        "cases": [{"speed": v, "omega": 20.0} for v in STRAIN_RATE_SPEEDS],
    },
    "ucs-heterogeneity": {
        "description": "omega 5, 10, 20 at 2 m/s (paper samples 1-3)",
        "cases": [{"speed": 2.0, "omega": w} for w in (5.0, 10.0, 20.0)],
    },
}


def case_name(case: dict) -> str:
    return "-".join(f"{k}{v:g}" if isinstance(v, float) else f"{k}{v}" for k, v in case.items())


def completed_summary(run_dir: Path, case: dict) -> dict | None:
    """The summary of an earlier complete run of exactly this case by this code, if there is one (resume): its
    config holds the case's parameters and the code fingerprint of today's source (a run by other code, or
    before the fingerprint was recorded, is redone: a changed default would otherwise be read from old runs)."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
        config = json.loads((run_dir / "config.json").read_text())
    except (OSError, ValueError):
        return None
    if summary.get("status") != "completed":
        return None
    if any(config["params"].get(k) != v for k, v in case.items()):
        return None
    if config.get("versions", {}).get("code") != code_fingerprint():
        return None
    return summary


