"""The ucs scene at a coarse resolution (dx = 5 mm, 480 particles): the paper's trends, over seeds.

Single runs of a heterogeneous specimen are noisy; each comparison uses the mean of three
seeds. The asserted orderings are the paper's qualitative findings (PHYSICS.md s.5); the
margins measured at this resolution under the default law (the fault law; peaks: homogeneous
177, omega 20 ~145, omega 5 ~75 MPa at 2 m/s; 0.4 m/s ~136 vs 20 m/s ~191 MPa) are many times the
seed-to-seed scatter.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from gpdwarp.run.runner import Run
from gpdwarp.scenarios.ucs import UCS

SEEDS = (1, 2, 3)
DX = 5.0e-3


def ensemble(**params):
    out = []
    for seed in SEEDS:
        out.append(Run(UCS({"dx": DX, "seed": seed, **params}), None, quiet=True).execute())
    return out


@pytest.fixture(scope="module")
def runs():
    return {
        "homogeneous": ensemble(speed=2.0, omega=None),
        "omega5": ensemble(speed=2.0, omega=5.0),
        "omega20": ensemble(speed=2.0, omega=20.0),
        "slow": ensemble(speed=0.4, omega=20.0),
        "fast": ensemble(speed=20.0, omega=20.0),
    }


def mean(rs, key):
    return float(np.mean([r[key] for r in rs]))


def test_heterogeneity_weakens_the_specimen(runs):
    assert mean(runs["homogeneous"], "peak_stress") > mean(runs["omega5"], "peak_stress")
    assert mean(runs["omega5"], "peak_stress") < mean(runs["omega20"], "peak_stress")
    assert mean(runs["omega5"], "crack_initiation_stress") < mean(runs["omega20"], "crack_initiation_stress")


def test_strain_rate_raises_strength(runs):
    assert mean(runs["fast"], "peak_stress") > mean(runs["slow"], "peak_stress")


def test_strain_rate_raises_fragmentation(runs):
    """The paper's finding that faster loading breaks the prism into more pieces: at dx 5 mm the default
    law (the fault law) leaves 2, 2, 2 pieces at 20 m/s and 1, 2, 1 at 0.4 m/s (mean 2 > 1.33; at dx 2 mm
    the nine speeds go 1, 2, 1, 2, 2, 2, 2, 2, 2 from 0.06 to 40 m/s, docs/studies/ucs-strain-rate.md).
    A weak trend, far from the paper's many fragments at high rates, but the sign is the paper's. Under
    the particle law (the default before 2026-12-23) the failed region grows like a cavity until no piece
    of 1% is left at either speed (0, 0, 0 at 20 m/s; 1, 0, 0 at 0.4 m/s), and this test was a strict
    xfail (docs/fracture.md, "What the pictures mean")."""
    assert mean(runs["fast"], "fragments") > mean(runs["slow"], "fragments")


def test_runs_answer_and_report(runs):
    for rs in runs.values():
        for r in rs:
            assert r["status"] == "completed" and r["stopped"] == "answered"
            assert r["damaged_fraction"] == pytest.approx(r["tensile_fraction"] + r["shear_fraction"])
            assert r["failure_mode"] in ("tensile splitting", "mixed shear-tension", "shear")
            assert r["peak_stress"] > 0 and 0 < r["peak_strain"] < 0.02


def test_cli_ucs_records_seed_and_fields(tmp_path):
    out = tmp_path / "ucs"
    subprocess.run([sys.executable, "-m", "gpdwarp", "run", "ucs", "--set", f"dx={DX}", "--set", "speed=20",
                    "--set", "seed=11", "--out", str(out), "--quiet"], check=True, timeout=600)
    config = json.loads((out / "config.json").read_text())
    assert config["params"]["seed"] == 11 and config["params"]["omega"] == 20.0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("crack_initiation_stress", "peak_stress", "peak_strain", "coalescence_time", "fragments",
                "fragment_volumes", "tensile_fraction", "shear_fraction", "failure_mode", "strain_rate_at_peak"):
        assert key in summary, key
    # the platen speed at the peak, from the scene's ramp law, against the platen's recorded travel:
    # a central difference of a displacement that is quadratic (ramp) or linear in time is exact
    # up to the records' float rounding, hence 1%; at 20 m/s the ramp is 24 us (scenarios/ucs.py),
    # short enough that the platen has its speed when the specimen peaks: the DIF is measured at
    # the nominal rate
    import csv

    rows = list(csv.DictReader(open(out / "history.csv")))
    t = np.array([float(r["time"]) for r in rows])
    d = np.array([float(r["platen_displacement"]) for r in rows])
    k = int(np.argmin(abs(t - summary["peak_time"])))
    measured = abs(d[k + 1] - d[k - 1]) / (t[k + 1] - t[k - 1])
    assert summary["platen_speed_at_peak"] == pytest.approx(measured, rel=0.01)
    assert summary["strain_rate_at_peak"] == pytest.approx(summary["platen_speed_at_peak"] / 0.06)
    assert summary["strain_rate_at_peak"] == pytest.approx(summary["strain_rate"], rel=1e-9)
    assert summary["peak_time"] > summary["ramp_time"]
    import meshio

    frames = sorted((out / "frames").glob("*.vtu"))
    last = meshio.read(frames[-1])
    assert {"damage_mode", "damage_time", "fragment_id", "sigma_c"} <= set(last.point_data)
    assert np.isfinite(last.point_data["stress"]).all()


# Energy bookkeeping of a fracture run: kinetic + strain + contact + viscous + hourglass + damage
# dissipation (+ friction under the fault law) against the initial energy, the platens' work and the
# (numerical) re-forming energy, booked per particle on the step path (gpdwarp/core/energy.py:
# EnergyLedger). Measured over these 15 runs under the default law (the fault law; largest |error| per
# case): homogeneous 0.0006, omega 5 0.0010, omega 20 0.0008, 0.4 m/s 0.0009, 20 m/s 0.0026, so the
# project's bound of 2% holds with a margin of 8; a term missing or counted twice moves the balance by
# far more (the damage dissipation and the friction are tens of per cent of the platens' work). Under
# the particle law (the default before 2026-12-23) the failure cascade's time integration gave 0.007,
# 0.041, 0.019, 0.025, 0.014 and the bound here was 6%.
ENERGY_BALANCE_BOUND = 0.02


def test_fracture_runs_balance_their_energy(runs):
    worst = {k: max(max(abs(r["energy_balance_error_min"]), abs(r["energy_balance_error_max"])) for r in rs)
             for k, rs in runs.items()}
    print("largest |energy balance error| per case:", {k: f"{v:.4f}" for k, v in worst.items()})
    assert max(worst.values()) < ENERGY_BALANCE_BOUND
