"""Does crack closure by particle contact stop the pulverisation of the ucs specimen? (docs/experiments/README.md)

Particle contact (kernels/contact.py) normally acts below 0.8 dx, so a damaged particle must be
squeezed by 20% before it pushes back; under the 0.4% strain of a ucs peak it never does and a
failed region is a cavity. Here contact starts at the lattice spacing (ratio 1.0), so a damaged
particle resists compression at once, as a closed crack would. The script changes the model
constants for this process only and prints one line per case:

    .venv/bin/python docs/experiments/contact_closure.py            # ~2 minutes on 2 cores
"""

import json

import gpdwarp.core.model as model
from gpdwarp.run.runner import Run, SimulationError
from gpdwarp.scenarios.ucs import UCS

CASES = [  # (contact distance / dx, contact stiffness / (E dx), platen speed m/s)
    (0.8, 1.0, 2.0), (1.0, 1.0, 2.0), (1.0, 0.3, 2.0),
    (0.8, 1.0, 20.0), (1.0, 1.0, 20.0), (1.0, 0.3, 20.0),
]

print("| contact distance / dx | stiffness / (E dx) | speed (m/s) | peak (MPa) | damaged | fragments | outcome |")
print("|---|---|---|---|---|---|---|")
for ratio, stiffness, speed in CASES:
    model.CONTACT_DISTANCE_RATIO, model.CONTACT_PENALTY_FACTOR = ratio, stiffness
    try:
        scene = UCS({"speed": speed, "omega": 20.0, "seed": 1, "damage_law": "particle"})
        s = Run(scene, None, device="cpu", quiet=True).execute()
        print(f"| {ratio} | {stiffness} | {speed:g} | {s['peak_stress'] / 1e6:.1f} | {s['damaged_fraction']:.1%} | "
              f"{s['fragments']} | completed |", flush=True)
    except SimulationError as e:
        print(f"| {ratio} | {stiffness} | {speed:g} | - | - | - | stopped by the {e.field} guard at t = {e.time * 1e6:.1f} us |", flush=True)
