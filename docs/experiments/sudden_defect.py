"""The single defect made under load: does a sudden failure cascade where a pre-existing pore arrests?

NOT part of the package (docs/experiments/README.md, "Measured: loading 33 times slower").

    python docs/experiments/sudden_defect.py [LAW] [RELEASE_MPA ...]   # default: pair 0 92 120 140

The uniform-strength prism of tests/test_pair_law.py (gpdwarp/studies/verification.py
single_defect: omega none, dx 2 mm, 0.4 m/s) loaded to RELEASE_MPA intact; then, in one step, the
particle nearest the centre loses all its pairs (pair law: broken by hand, a cavity; particle
law: released) and the loading goes on to 150 MPa (75% of sigma_c) or until more than 500
particles have failed. RELEASE 0 is the test's pore, failed before loading. Prints, per case, the
failures at 110, 130 and 150 MPa and the farthest of them from the pore [dx]: if a failure made
under load runs away where the same pore made before loading arrests, the cascade in the
heterogeneous prism is driven by the sudden release (its stress wave), not by the static
concentration around a failed particle. About 2 minutes a case on one core.
"""

from __future__ import annotations

import sys

import numpy as np
import warp as wp

wp.config.quiet = True

MARKS = (110.0e6, 130.0e6, 150.0e6)


def case(law: str, release: float, max_failed: int = 500, speed: float = 0.4) -> list[tuple]:
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    run = Run(UCS({"omega": None, "speed": speed, "damage_law": law}), None, quiet=True)
    model, solver = run.model, run.solver
    X = model.reference_positions_host.astype(np.float64)
    pore = int(np.argmin(np.linalg.norm(X - X.mean(axis=0), axis=1)))
    distance = np.linalg.norm(X - X[pore], axis=1) / model.dx
    off = model.neighbour_offsets.numpy()
    top = model.plane_index("top")

    def farthest(failed):
        return float(distance[failed].max()) if failed.any() else 0.0

    def make_pore():
        state = run.state
        state.particle_damage.numpy()[pore] = 1
        state.particle_damage_time.numpy()[pore] = float(state.time) if hasattr(state, "time") else 0.0
        if law == "pair":
            own = np.arange(off[pore], off[pore + 1])
            solver.law.break_pairs(np.concatenate([own, model.pair_twin.numpy()[own]]), pore)
        else:
            solver.reset_caches(state)
        solver.update_forces(state)

    if release <= 0.0:
        make_pore()
    made = release <= 0.0
    out, marks = [], list(MARKS)
    stress, failed = 0.0, run.state.particle_damage.numpy() != 0
    while marks and failed.sum() <= max_failed:
        for _ in range(20):
            solver.step(run.state, run.state_next, run.dt)
            run.state, run.state_next = run.state_next, run.state
        stress = float(run.state.plane_force.numpy()[:, top].sum()) / run.scene.probe.area
        failed = run.state.particle_damage.numpy() != 0
        if not made and stress >= release:
            before = int(failed.sum())
            make_pore()
            made = True
            out.append(("pore made", stress, before, 0.0))
            failed = run.state.particle_damage.numpy() != 0
        while marks and stress >= marks[0]:
            marks.pop(0)
            out.append((f"{stress / 1e6:.0f} MPa", stress, int(failed.sum()), farthest(failed)))
    if marks:
        out.append((f"stopped: > {max_failed} failed", stress, int(failed.sum()), farthest(failed)))
    return out


def main():
    law = sys.argv[1] if len(sys.argv) > 1 else "pair"
    releases = [float(a) * 1e6 for a in sys.argv[2:]] or [0.0, 92.0e6, 120.0e6, 140.0e6]
    print(f"| law | pore made at | at | platen stress (MPa) | failed (the pore included) | farthest (dx) |")
    print("|---|---|---|---|---|---|")
    for release in releases:
        where = "before loading" if release <= 0.0 else f"{release / 1e6:g} MPa"
        for label, stress, failed, far in case(law, release):
            print(f"| {law} | {where} | {label} | {stress / 1e6:.1f} | {failed} | {far:.1f} |", flush=True)


if __name__ == "__main__":
    main()
