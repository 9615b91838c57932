"""Does re-forming a correction matrix over fewer pairs fail particles by itself? (docs/experiments/README.md)

When a failed particle's release completes, its neighbours drop it (and the pairs it cuts)
from their correction matrices and deformation gradients (kernels/correction.py). For a
linear displacement field that changes nothing (the patch test); near a failure the field is
not linear, and the neighbours' strain jumps at constant displacement. This script runs the
ucs scene (omega 20, seed 1, dx 2 mm, 2 m/s, the paper's law) step by step up to 140 us and,
after every step that flags corrections for re-forming, re-forms them at once and evaluates
the stress again at the same displacement, on a scratch state. It prints

- the strain energy the re-forming adds to the intact particles (sum of the jumps, and of the
  positive ones), against the work the platens have done by then;
- the particles the re-forming alone takes over the Hoek-Brown criterion (intact before it,
  failing after it at the same displacement), against all the failures of the run.

The scratch evaluation does not change the run: the flags and counters it would set are
restored, and the re-formed matrices are those the next step would form anyway.

    .venv/bin/python docs/experiments/truncation_energy.py       # ~2 minutes on 2 cores
"""

import numpy as np
import warp as wp

from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import damage as damage_kernels
from gpdwarp.scenarios.ucs import UCS
from gpdwarp.core.solver import GPDSolver

T_END = 140.0e-6

scene = UCS({"speed": 2.0, "omega": 20.0, "seed": 1, "damage_law": "particle"})
model, options = scene.build("cpu")
solver = GPDSolver(model, **options)
a, b, scratch = model.state(), model.state(), model.state()
dt = solver.stable_time_step()
jump, jump_positive, pushed, events = 0.0, 0.0, 0, 0
pushed_ids = set()
while a.time < T_END:
    solver.step(a, b, dt)
    if solver.particle_dirty.numpy().any():
        events += 1
        energy_before = b.particle_strain_energy.numpy().astype(np.float64)
        damage_before = b.particle_damage.numpy().copy()
        counter = wp.clone(solver.damage_counter)
        # what the next step does first: interaction factors at its time, then the flagged corrections
        damage_kernels.launch_interaction_factor(model, solver, solver.law, b, b.time + dt)
        correction_kernels.launch_correction(model, solver)
        dirty = wp.clone(solver.particle_dirty)
        wp.copy(scratch.particle_displacement, b.particle_displacement)  # the stress kernel reads the output state's
        damage_kernels.launch_stress(model, solver, solver.law, b, scratch, b.time, 0.0)
        wp.copy(solver.particle_dirty, dirty)
        wp.copy(solver.damage_counter, counter)
        keep = damage_before == 0  # intact particles: no release in progress changes their energy
        d = scratch.particle_strain_energy.numpy().astype(np.float64)[keep] - energy_before[keep]
        jump += float(d.sum())
        jump_positive += float(d[d > 0].sum())
        new = np.flatnonzero((damage_before == 0) & (scratch.particle_damage.numpy() != 0))
        pushed += new.size
        pushed_ids.update(new.tolist())
    a, b = b, a
work = float(a.particle_external_work.numpy().astype(np.float64).sum())
failed = int(np.count_nonzero(a.particle_damage.numpy()))
print(f"t = {a.time * 1e6:.1f} us, {events} steps re-formed corrections, platen work {work:.4f} J")
print(f"strain energy added by re-forming: {jump:+.4f} J in all ({jump / work:+.1%} of the work), "
      f"{jump_positive:.4f} J in the positive jumps")
print(f"particles the re-forming alone takes over the criterion: {len(pushed_ids)} of the {failed} failed "
      f"({len(pushed_ids) / max(failed, 1):.1%})")
