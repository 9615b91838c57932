"""ucs-elastic recovers the input E and nu (the paper's specimen and material)."""

import json
import subprocess
import sys

import numpy as np

from gpdwarp.run.runner import Run
from gpdwarp.scenarios.ucs_elastic import UCSElastic


def test_ucs_elastic_recovers_youngs_modulus_and_poisson_ratio(tmp_path):
    """Quasi-static compression (1 /s) of 60 x 50 x 20 mm at dx = 4 mm (900 particles).

    With mid-height gauges the response is the bulk one; what remains is inertia of the
    start-up ringing (<0.5% of the stress after the 100 us ramp), float32 round-off and how the
    lattice fills the prism. 2% on E and 5% on nu are the issue's bounds. Measured (E, nu):
    -0.39%, -0.60% at 4 mm; -1.57%, -1.85% at 3 mm; +0.93%, +0.77% at 2.5 mm; -0.7%, -0.8% at
    2 mm (`gpdwarp run ucs-elastic`, the README's verification table): the error does not shrink
    with dx (it is the lattice's fit to the prism's faces and the gauges' positions), so the
    coarsest spacing checks the same bound with the same margin as the paper's 2 mm, in a
    few seconds instead of a minute.
    """
    run = Run(UCSElastic({"dx": 4.0e-3}), tmp_path / "run", quiet=True)
    summary = run.execute()
    assert abs(summary["youngs_modulus_error"]) < 0.02, summary["youngs_modulus_measured"]
    assert abs(summary["poisson_ratio_error"]) < 0.05, summary["poisson_ratio_measured"]


def test_cli_smoke_run_directory(tmp_path):
    """`gpdwarp run ucs-elastic` end to end at a tiny size: run directory complete, state finite."""
    out = tmp_path / "tiny"
    cmd = [sys.executable, "-m", "gpdwarp", "run", "ucs-elastic", "--set", "dx=0.005", "--set", "strain_end=0.0001",
           "--set", "ramp_time=1e-5", "--out", str(out), "--quiet"]
    subprocess.run(cmd, check=True, timeout=600)
    for name in ("config.json", "history.csv", "summary.json", "frames.pvd"):
        assert (out / name).is_file(), name
    frames = sorted((out / "frames").glob("frame_*.vtu"))
    assert len(frames) >= 2
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    for key in ("youngs_modulus_measured", "poisson_ratio_measured", "particles", "steps", "wall_seconds",
                "particle_steps_per_second"):
        assert np.isfinite(summary[key]), key
    config = json.loads((out / "config.json").read_text())
    assert config["params"]["dx"] == 0.005 and "warp" in config["versions"]
    import meshio

    last = meshio.read(frames[-1])
    for name in ("displacement", "velocity", "stress"):
        assert np.isfinite(last.point_data[name]).all(), name
    # refusing to overwrite the run directory without --force, with exit code 2
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 2 and "--force" in again.stderr
