"""`gpdwarp calibrate` (gpdwarp.studies.calibrate.py, docs/rocks.md): the particles' strength of a user's rock from the
laboratory's UCS and UTS, and the material file a run reads."""

from __future__ import annotations

import contextlib
import io
import json

import pytest

import gpdwarp  # noqa: F401
from gpdwarp.cli import main
from gpdwarp.core.params_file import load_params_file
from gpdwarp.scenarios import get_scene

# the granite: E 60 GPa, nu 0.25, 2700 kg/m^3, UCS 200 MPa, m_i 32, UTS 10 MPa
GRANITE = ["youngs_modulus=60GPa", "poisson_ratio=0.25", "density=2700", "ucs=200MPa", "m_i=32", "uts=10MPa"]


def cli(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def calibrate_granite(tmp_path, rock: list[str]) -> tuple[int, str, dict]:
    """`gpdwarp calibrate` of `rock` (key=value) at dx 5 mm into tmp_path/cal: (exit code, what it printed and its
    error stream, calibration.json)."""
    sets = [a for kv in [*rock, "dx=0.005"] for a in ("--set", kv)]
    code, out, err = cli("calibrate", *sets, "--out", str(tmp_path / "cal"))
    print(out)
    return code, out + err, json.loads((tmp_path / "cal" / "calibration.json").read_text())


def assert_the_material_file_gives(folder, result: dict) -> None:
    """The material file calibrate wrote, read back, gives the ucs scene its constants."""
    params = load_params_file(folder / "material.toml")
    scene = get_scene("ucs")({**params, "dx": 0.005})
    assert scene.material.sigma_c == pytest.approx(result["sigma_c"], rel=1e-12)
    assert scene.material.hb_m == pytest.approx(result["hb_m"], rel=1e-12)
    assert scene.material.youngs_modulus == 60e9 and scene.material.density == 2700.0


def test_calibrate_the_granite_to_its_ucs(tmp_path):
    """The granite at dx 5 mm (the coarsest the 20 mm prism takes; a user calibrates at the dx they will run)
    without its UTS: m is its m_i and sigma_c the one at which the slow ucs meets the laboratory's UCS, within the
    tolerance, 2% (the issue asks 5%), and the runs it took printed. The material file read back gives the scene
    those constants."""
    code, out, result = calibrate_granite(tmp_path, [g for g in GRANITE if not g.startswith("uts=")])
    assert code == 0, out
    assert result["converged"] and abs(result["ucs_error"]) <= 0.02 and result["uts_error"] is None
    assert f"calibrated in {result['runs']} runs" in out
    assert out.count("  run ") == result["runs"]
    # the first round is the documented rule (sigma_c = ucs, m = m_i), a particle-level guess
    assert result["rounds"][0]["sigma_c"] == pytest.approx(200e6)
    assert result["hb_m"] == pytest.approx(32.0)
    assert_the_material_file_gives(tmp_path / "cal", result)


def test_calibrate_the_granite_to_its_ucs_and_uts(tmp_path):
    """The granite at dx 5 mm (the coarsest the 20 mm prism takes; a user calibrates at the dx they will run):
    the lab's UCS and UTS within the tolerance, 2% (the issue asks 5%), and the runs it took printed. Measured: 6
    runs, ucs 200.1 MPa (+0.0%) and sigma_t 10.05 MPa (+0.5%) at sigma_c 259.4 MPa, m 36.63. The material file
    read back gives the scene those constants."""
    code, out, result = calibrate_granite(tmp_path, GRANITE)
    assert code == 0, out
    assert result["converged"] and abs(result["ucs_error"]) <= 0.02 and abs(result["uts_error"]) <= 0.02
    assert f"calibrated in {result['runs']} runs" in out
    assert out.count("  run ") == result["runs"]
    # the first round is the documented rule (sigma_c = ucs, m from the uts), a particle-level guess
    assert result["rounds"][0]["sigma_c"] == pytest.approx(200e6)
    assert_the_material_file_gives(tmp_path / "cal", result)


def test_calibrate_says_when_the_disc_does_not_follow_the_particles_tensile_strength(tmp_path):
    """The same granite with its UTS, 10 MPa, under mode_rule = strength: its disc's failures are tensile, and
    under their crack band a 50 mm disc of this rock is a fracture test, not a strength test: its
    characteristic length E G_I / UTS^2 is 22.5 mm (K_IC 1.5 MPa m^0.5) and the band spends about 2.4 G_I
    per crack area, so the disc's sigma_t barely moves with the particles' tensile strength
    (measured at dx 5 mm: 17.5 and 17.7 MPa as the criterion's tension fell from 10.0 to 5.7 MPa; at the scenes'
    dx 2 / 2.5 mm 14.8, 13.8 and 14.4 MPa as m went from 20 to 63). Asserted: calibrate stops once the disc has
    not followed (FOLLOW_SHARE of the criterion's move), after its second Brazilian run, with exit code 3, the
    reason and the characteristic length printed, and the material file of the last constants written."""
    code, out, result = calibrate_granite(tmp_path, [*GRANITE, "mode_rule=strength"])
    assert code == 3 and not result["converged"]
    assert result["runs"] == 4 and out.count("  run ") == 4
    assert "does not follow the particles' tensile strength" in out and "22.5 mm" in out
    assert result["stopped_because"] and (tmp_path / "cal" / "material.toml").exists()


@pytest.mark.parametrize("sets, named", [
    (["youngs_modulus=60e9"], "'ucs'"),  # the paper's rock has no laboratory UCS: nothing to calibrate to
    (["ucs=200e6", "sigma_c=250e6"], "'sigma_c'"),  # calibrate finds it
    (["ucs=200e6", "speed=1"], "'speed'"),  # calibrate sets it (--ucs-speed)
    (["ucs=200e6", "notch_width=1e-3"], "'notch_width'"),  # neither ucs's nor brazilian's
    (["ucs=200e6", "uts=300e6"], "'uts'"),  # above the UCS: no m > 0
])
def test_calibrate_refuses_what_it_cannot_use_in_one_line(sets, named, tmp_path):
    code, _, err = cli("calibrate", *[a for kv in sets for a in ("--set", kv)], "--out", str(tmp_path / "cal"))
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("gpdwarp: error:") and named in lines[0], err
    assert not (tmp_path / "cal").exists()
