"""The damage-law interface (gpdwarp/core/laws/): a law written in one new file runs through the CLI,
`damage_law = none` is elastic rock, a law's options are its own, and the host's platen ramp is the
kernels' own."""

from __future__ import annotations

import contextlib
import io
import json
import textwrap

import numpy as np
import pytest
import warp as wp

from gpdwarp.cli import main

# A toy law in a file of its own, as a user would write it: a failed particle keeps half the stress
# of its strain (a soft inclusion), the other half of its strain energy booked as dissipated at the
# step it fails. It uses the shared pieces of kernels/stress.py and nothing of the shipped laws.
TOY_LAW = '''
import warp as wp

from gpdwarp.core.laws import DamageLaw, register_law
from gpdwarp.kernels.launch import launch_split
from gpdwarp.kernels.material import cauchy_stress
from gpdwarp.kernels.stress import kept_law_inputs, kept_law_outputs, kept_strain_and_onset

wp.set_module_options({"enable_backward": False})


@wp.kernel
def half_stress(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    pair_broken: wp.array[wp.uint8],
    particle_volume: wp.array[float],
    particle_correction: wp.array[wp.mat33],
    particle_sigma_c: wp.array[float],
    particle_breakable: wp.array[wp.int32],
    displacement: wp.array[wp.vec3],
    interaction: wp.array[float],
    damage_in: wp.array[wp.int32],
    damage_time_in: wp.array[float],
    damage_dissipation_in: wp.array[float],
    lame_lambda: float,
    shear_modulus: float,
    hb_m: float,
    hb_s: float,
    tensile_ratio: float,
    time: float,
    # outputs
    deformation_gradient: wp.array[wp.mat33],
    stress: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    strain_energy: wp.array[float],
    damage_out: wp.array[wp.int32],
    damage_time_out: wp.array[float],
    damage_dissipation_out: wp.array[float],
    last_strain: wp.array[wp.mat33],
    damage_counter: wp.array[wp.int32],
):
    i = wp.tid() + particle_offset
    F, E, S, d, E_last = kept_strain_and_onset(
        i, neighbour_offsets, neighbour_indices, pair_gradient, pair_broken, particle_correction, particle_sigma_c,
        particle_breakable, displacement, interaction, damage_in, damage_time_in, lame_lambda, shear_modulus, hb_m,
        hb_s, tensile_ratio, 0, time, deformation_gradient, damage_out, damage_time_out, last_strain,
        damage_counter)
    f = 1.0
    psi_V = 0.5 * wp.ddot(S, E) * particle_volume[i]
    dissipated = damage_dissipation_in[i]
    if d != 0:
        f = 0.5
        if damage_in[i] == 0:
            dissipated += 0.5 * psi_V  # the half it no longer holds, at the step it fails
    damage_dissipation_out[i] = dissipated
    stress[i] = f * cauchy_stress(F, S)
    pk1_corrected[i] = f * (F * S * particle_correction[i])
    strain_energy[i] = f * psi_V


@register_law
class HalfStress(DamageLaw):
    name = "halfstress"
    description = "toy: a failed particle keeps half its stress"

    def __init__(self, solver, **options):
        super().__init__(solver, **options)
        n = solver.model.particle_count
        self.last_strain = wp.zeros(n, dtype=wp.mat33, device=solver.model.device)

    def _launch(self, solver, state_in, state_out, time):
        m = solver.model
        mat = m.material
        solver.ensure_correction()
        launch_split(half_stress, m, solver.threads,
                     inputs=[*kept_law_inputs(m, solver, state_in, state_out), mat.lame_lambda, mat.shear_modulus, mat.hb_m, mat.hb_s,
                             mat.tensile_strength_ratio, float(time)],
                     outputs=[*kept_law_outputs(solver, state_out), self.last_strain, solver.damage_counter])

    def step(self, solver, state_in, state_out, time, dt):
        self._launch(solver, state_in, state_out, time)

    def stress(self, solver, before, state):
        self._launch(solver, before, state, state.time)
'''


def cli(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(autouse=True)
def one_thread(monkeypatch):
    monkeypatch.setenv("GPDWARP_THREADS", "1")


@pytest.fixture(scope="module")
def toy_law_file(tmp_path_factory):
    """The toy law's file, written once: a law registers once per process, from one file."""
    path = tmp_path_factory.mktemp("plugin") / "half_stress_law.py"
    path.write_text(textwrap.dedent(TOY_LAW))
    return path


def test_a_law_in_one_new_file_runs_ucs_through_the_cli(tmp_path, toy_law_file):
    """The toy law registers from its own file (--plugin), `gpdwarp list` shows it, ucs runs with it, and
    what it does is what it says: failed particles carry half the stress of their strain, and the energy
    balance closes with the half it let go booked as damage dissipation."""
    law_file = toy_law_file
    code, listing, _ = cli("--plugin", law_file, "list")
    assert code == 0 and "halfstress: toy: a failed particle keeps half its stress" in listing
    out = tmp_path / "run"
    code, text, err = cli("--plugin", law_file, "run", "ucs", "--set", "damage_law=halfstress", "--set", "dx=0.005",
                          "--set", "speed=20", "--out", out, "--quiet")
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    config = json.loads((out / "config.json").read_text())
    assert summary["status"] == "completed" and summary["damage_law"] == "halfstress"
    assert config["damage_law"]["name"] == "halfstress" and config["plugins"] == [str(law_file.resolve())]
    assert 0.1 < summary["damaged_fraction"] <= 1.0
    # the balance closes as for the shipped laws at this size (tests/test_ucs_fracture.py: 0.7-4.1% at dx 5 mm)
    assert abs(summary["energy_balance_error_max"]) < 0.05
    # failed particles are not traction free (the particle law's are exactly zero): the next test checks
    # that they carry half the stress of their strain
    import meshio

    last = sorted((out / "frames").glob("frame_*.vtu"))[-1]
    mesh = meshio.read(last)
    failed = mesh.point_data["damage_mode"] != 0
    assert failed.any() and np.all(np.abs(mesh.point_data["stress"][failed]).max(axis=1) > 0.0)


def test_the_toy_law_keeps_half_the_stress_exactly(toy_law_file):
    """At a uniform strain past the criterion, a failed particle's stress is half the intact one's."""
    from gpdwarp.run.plugins import load_plugin
    from helpers import block, set_displacement

    load_plugin(toy_law_file)
    model, solver = block((0.010, 0.010, 0.010), 2.0e-3, "cpu", damage=True, damage_law="halfstress")
    _, intact = block((0.010, 0.010, 0.010), 2.0e-3, "cpu", damage=False)
    X = model.reference_positions_host.astype(np.float64)
    strain = np.diag([-0.008, 0.002, 0.002])  # 256 MPa of axial compression: past every particle's 185 MPa
    states = []
    for s in (solver, intact):
        state = model.state()
        set_displacement(state, X @ strain.T)
        s.update_forces(state)
        states.append(state)
    failed = states[0].particle_damage.numpy() != 0
    assert failed.all()
    np.testing.assert_allclose(states[0].particle_stress.numpy(), 0.5 * states[1].particle_stress.numpy(),
                               rtol=0, atol=1e-6 * 256e6)


def test_damage_law_none_is_elastic_rock_with_ucs_elastic_modulus(tmp_path):
    """ucs under damage_law = none runs to its strain cap with nothing damaged; its modulus (the ucs
    summary's fit before failure) is ucs-elastic's within 1%: the same discretisation, measured at the
    fracture scene's rate (2 m/s) instead of ucs-elastic's quasi-static 0.06 m/s. 1% is the issue's
    figure; the two fits differ by the 2 m/s loading's inertia, well under it (printed)."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS
    from gpdwarp.scenarios.ucs_elastic import UCSElastic

    s = Run(UCS({"dx": 0.005, "damage_law": "none"}), None, quiet=True).execute()
    e = Run(UCSElastic({"dx": 0.005}), None, quiet=True).execute()
    assert s["damaged_fraction"] == 0.0 and s["stopped"] == "time cap" and s["fragments"] == 1
    assert s["simulated_time"] >= 0.02 * 0.060 / 2.0  # the strain cap
    ratio = s["youngs_modulus_measured"] / e["youngs_modulus_measured"]
    print(f"E(ucs, none) / E(ucs-elastic) - 1 = {ratio - 1:+.4f}")
    assert abs(ratio - 1.0) < 0.01


def test_a_law_option_belongs_to_its_law():
    """release is the fault law's: with another law the CLI refuses it (exit 2, naming it), and the
    solver refuses an option its law does not have."""
    code, _, err = cli("validate", "ucs", "--set", "damage_law=phasefield", "--set", "release=linear")
    assert code == 2 and "release" in err and "fault" in err
    from gpdwarp import GPDSolver
    from helpers import block

    model, _ = block((0.006, 0.006, 0.006), 2.0e-3, "cpu")
    with pytest.raises(ValueError, match="release_time"):
        GPDSolver(model, damage=True, damage_law="phasefield", release_time=1e-6)
    GPDSolver(model, damage=True, damage_law="phasefield", release=None)  # off: ignored
    with pytest.raises(ValueError, match="damage_law = 'nonesuch' is not accepted: one of particle"):
        GPDSolver(model, damage=True, damage_law="nonesuch")


def test_the_band_width_belongs_to_the_crack_band():
    """band_width is the crack band's h: the CLI refuses it under release = linear (exit 2, naming both) and
    outside 0.5-4 spacings (the parameter's range), and takes it under the band."""
    code, _, err = cli("validate", "nscb", "--set", "release=linear", "--set", "band_width=2")
    assert code == 2 and "band_width" in err and "release = band" in err
    code, _, err = cli("validate", "nscb", "--set", "band_width=5")
    assert code == 2 and "band_width" in err and "0.5 <= value <= 4" in err
    code, _, err = cli("validate", "nscb", "--set", "band_width=2")
    assert code == 0, err


def test_the_host_platen_ramp_is_the_kernels_own():
    """Plane.travel (host, what the probes report) and ramped_travel on the device (what the platen
    does) agree: to float32 round-off, 2 ulp of the travel."""
    from gpdwarp.core.model import Plane
    from gpdwarp.kernels.contact import ramped_travel

    ramp = 30.0e-6
    plane = Plane("top", (0, 0, 0), (0, -1, 0), (0, -2.0, 0), ramp_time=ramp)
    t = np.linspace(0.0, 4 * ramp, 101)
    host = np.array([plane.travel(x) for x in t])
    dev = wp.zeros(len(t), dtype=float)
    wp.launch(_device_travel_kernel(), dim=len(t), inputs=[wp.array(t.astype(np.float32), dtype=float), ramp],
              outputs=[dev])
    np.testing.assert_allclose(dev.numpy(), host, rtol=2.4e-7, atol=1e-12)
    assert host[-1] == pytest.approx(3.5 * ramp, rel=1e-12)
    assert ramped_travel(0.5 * ramp, ramp) == pytest.approx(0.125 * ramp, rel=1e-12)


def _device_travel_kernel():
    from gpdwarp.kernels.contact import ramped_travel

    @wp.kernel
    def device_travel(times: wp.array[float], ramp: float, out: wp.array[float]):
        i = wp.tid()
        out[i] = ramped_travel(times[i], ramp)

    return device_travel
