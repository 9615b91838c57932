"""The ucs scene at a coarse resolution (dx = 5 mm, 480 particles): the paper's trends, over seeds.

Single runs of a heterogeneous specimen are noisy; each comparison uses the mean of three
seeds. The asserted orderings are the paper's qualitative findings (PHYSICS.md s.5); the
margins measured at this resolution (peaks: homogeneous 177, omega 20 ~143, omega 5 ~68 MPa
at 2 m/s; 0.4 m/s ~136 vs 20 m/s ~174 MPa) are many times the seed-to-seed scatter.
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


@pytest.mark.xfail(strict=True, reason=(
    "known model limitation, docs/fracture.md 'Pulverisation': with the paper's traction-free damaged "
    "particles (the default law) the failed region grows like a cavity until every breakable particle has "
    "failed, at 0.4 and at 20 m/s alike, so no intact fragment of 1% of the specimen survives at either "
    "speed; the pair and phase-field laws leave one piece at both (docs/fracture.md, 'Where the new laws "
    "fall short')"))
def test_strain_rate_raises_fragmentation(runs):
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
# dissipation against the initial energy, the platens' work and the (numerical) re-forming
# energy, the last three booked per particle on the step path (gpdwarp/core/energy.py:
# EnergyLedger). What is left is time integration through the failure cascade: at dx = 5 mm,
# homogeneous, 2 m/s, seed 1 the final error is +0.74%, -0.15%, -0.07% at dt, dt/2, dt/4.
# Measured over these 15 runs (largest |error| per case): homogeneous 0.007, omega 5 0.041,
# omega 20 0.019, 0.4 m/s 0.025, 20 m/s 0.014. The bound leaves room for a change of seeds; a
# term missing or counted twice moves the balance by far more (the damage dissipation is about
# 60% of the platens' work in these runs, the re-forming energy -6%).
ENERGY_BALANCE_BOUND = 0.06


def test_fracture_runs_balance_their_energy(runs):
    worst = {k: max(max(abs(r["energy_balance_error_min"]), abs(r["energy_balance_error_max"])) for r in rs)
             for k, rs in runs.items()}
    print("largest |energy balance error| per case:", {k: f"{v:.4f}" for k, v in worst.items()})
    assert max(worst.values()) < ENERGY_BALANCE_BOUND
