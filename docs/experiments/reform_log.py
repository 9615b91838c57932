"""Where a fault-law run's re-forms add energy: every re-form (FaultLaw.end_step) that adds more than a
threshold, with the particles that gained most: their gain, their energy before and after, crack damage,
mode (1 tensile, 2 shear), open, whether they cut pairs (a band crack) or are released, and the largest
eigenvalue of their correction L (1 / the floor, 20, where their neighbourhood no longer spans 3D).

    python docs/experiments/reform_log.py [--scene nscb] [--set KEY=VALUE ...] [--time-cap T] [--threshold J]

docs/fracture.md (the fault law, item 8) quotes it on `--set release=band --time-cap 175e-6`.
"""

from __future__ import annotations

import argparse

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="nscb", choices=("nscb", "ucs"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--time-cap", type=float, default=175e-6)
    ap.add_argument("--threshold", type=float, default=2e-4, help="J added by one re-form")
    ap.add_argument("--top", type=int, default=4)
    args = ap.parse_args(argv)
    from gpdwarp.core.laws.fault import FaultLaw
    from gpdwarp.core.params import parse_assignments
    from gpdwarp.run.runner import Run

    if args.scene == "nscb":
        from gpdwarp.scenarios.nscb import NSCB as Scene
    else:
        from gpdwarp.scenarios.ucs import UCS as Scene
    params = {"damage_law": "fault", "time_cap": args.time_cap, **parse_assignments(args.set)}
    original = FaultLaw.end_step

    def logged(self, solver, state):
        before = state.particle_reform_energy.numpy().copy()
        energy_before = state.particle_strain_energy.numpy().copy()
        original(self, solver, state)
        gain = state.particle_reform_energy.numpy() - before
        if gain.sum() <= args.threshold:
            return
        energy = state.particle_strain_energy.numpy()
        top = np.argsort(-gain)[: args.top]
        L = solver.particle_correction.numpy()[top]
        eig = [np.linalg.eigvalsh(0.5 * (m + m.T)).max() for m in L]
        print(f"t {state.time * 1e6:.2f} us: re-formed +{gain.sum():.3e} J (top {args.top}: {gain[top].sum():.3e} J)")
        for k, i in enumerate(top):
            print(f"   particle {i}: +{gain[i]:.2e} J, {energy_before[i]:.2e} -> {energy[i]:.2e} J, "
                  f"d {self.fault_damage.numpy()[i]:.3f}, mode {state.particle_damage.numpy()[i]}, "
                  f"open {self.fault_open.numpy()[i]}, cuts {solver.particle_cuts.numpy()[i]}, "
                  f"released {self.fault_released.numpy()[i]}, max eig L {eig[k]:.2f}")

    FaultLaw.end_step = logged
    Run(Scene(params), None, quiet=True).execute()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
