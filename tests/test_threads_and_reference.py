"""Results do not depend on the host thread count, and the NumPy reference step of the
benchmark computes the same forces as the Warp kernels."""

import numpy as np
import pytest

from gpdwarp import GPDSolver
from gpdwarp.studies.reference_numpy import NumpyElasticStep
from gpdwarp.scenarios.ucs import UCS


def run_fracture(threads: int, steps: int = 400, law: str = "particle"):
    """A coarse ucs specimen loaded hard enough to fail and bring contact in, run for `steps` steps."""
    scene = UCS({"dx": 5.0e-3, "speed": 20.0, "ramp_time": 5.0e-6, "damage_law": law})
    model, options = scene.build("cpu")
    solver = GPDSolver(model, threads=threads, **options)
    a, b = model.state(), model.state()
    dt = solver.stable_time_step()
    for _ in range(steps):
        solver.step(a, b, dt)
        a, b = b, a
    return a.numpy(), solver


@pytest.mark.parametrize("law", ["particle", "fault", "phasefield"])
def test_bit_identical_for_one_and_two_threads(law):
    """Every pair kernel gathers over its own particle, so the split of the particle range over threads
    cannot change a single bit (kernels/launch.py)."""
    one, s1 = run_fracture(1, law=law)
    two, s2 = run_fracture(2, law=law)
    assert np.count_nonzero(one["particle_damage"]) > 0 and s1.contact_active  # damage and contact exercised
    for name in one:
        assert np.array_equal(one[name], two[name]), name
    # every array of the solver and its law (the fault law's crack planes, slips and releases, the phase
    # field's damage and driving force, the cut pairs)
    arrays1, arrays2 = s1.arrays(), s2.arrays()
    assert arrays1.keys() == arrays2.keys() and "pair_broken" in arrays1
    for name in arrays1:
        assert np.array_equal(arrays1[name].numpy(), arrays2[name].numpy()), name


def test_numpy_reference_matches_warp_forces(rng):
    """Same equations in float64 NumPy: forces agree to float32 round-off (1e-4 of the largest)."""
    scene = UCS({"dx": 5.0e-3})
    model, _ = scene.build("cpu")
    solver = GPDSolver(model, damage=False, viscosity_alpha=0.0)
    X = model.reference_positions_host.astype(np.float64)
    u = X * np.array([2e-4, -1e-3, 2e-4]) + rng.normal(0.0, 1e-6, X.shape)  # affine plus noise for hourglass
    state = model.state()
    state.particle_displacement.assign(u.astype(np.float32))
    state.force_valid = False
    solver.update_forces(state)
    warp_force = state.particle_force.numpy().astype(np.float64) - _plane_forces(model, state)
    ref = NumpyElasticStep(model, solver.hourglass_alpha).forces(state.particle_displacement.numpy().astype(np.float64))
    assert np.abs(warp_force - ref).max() < 1e-4 * np.abs(ref).max()


def _plane_forces(model, state):
    f = np.zeros((model.particle_count, 3))
    fn = state.plane_force.numpy()[:, : model.plane_count]
    for k, plane in enumerate(model.planes):
        f += fn[:, k : k + 1] * np.asarray(plane.normal)[None, :]
    return f
