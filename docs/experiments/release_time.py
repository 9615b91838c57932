"""Does a slower traction release stop the pulverisation of the ucs specimen? (docs/experiments/README.md)

A failed particle's interaction factor falls from 1 to 0 over release_time (kernels/damage.py),
by default dx / c_R (1 us at dx = 2 mm). A longer release lets a failed particle carry part of
its stress for longer, as a softening law would. This script runs the ucs scene (omega 20,
seed 1, dx 2 mm) with 0 (the paper's instantaneous release), 1, 5 and 20 times the default and
prints one line per case, with the time from 0.1% to 90% of the final damage:

    .venv/bin/python docs/experiments/release_time.py            # ~6 minutes on 2 cores
"""

from gpdwarp.run.runner import Run
from gpdwarp.scenarios.ucs import UCS


class SlowRelease(UCS):
    factor = 1.0

    def build(self, device):
        model, options = super().build(device)
        return model, {**options, "release_time": self.factor * model.dx / model.material.rayleigh_wave_speed}


print("| release time / (dx / c_R) | speed (m/s) | peak (MPa) | damaged | fragments | 0.1% -> 90% of the damage (us) |")
print("|---|---|---|---|---|---|")
for factor in (0.0, 1.0, 5.0, 20.0):
    for speed in (2.0, 20.0):
        SlowRelease.factor = factor
        scene = SlowRelease({"speed": speed, "omega": 20.0, "seed": 1, "damage_law": "particle"})
        run = Run(scene, None, device="cpu", quiet=True)
        s = run.execute()
        t = [r["time"] for r in run.history]
        d = [r["damaged_fraction"] for r in run.history]
        start = next(ti for ti, di in zip(t, d) if di >= 0.001)
        end = next(ti for ti, di in zip(t, d) if di >= 0.9 * max(d))
        print(f"| {factor:g} | {speed:g} | {s['peak_stress'] / 1e6:.1f} | {s['damaged_fraction']:.1%} | {s['fragments']} "
              f"| {(end - start) * 1e6:.1f} |", flush=True)
