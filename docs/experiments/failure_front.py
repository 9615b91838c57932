"""How fast does the failure spread through a ucs run? (docs/experiments/README.md)

Reads the last frame of a run directory, takes the first 20 failures as the origin and prints,
at 12 times between the first and the last failure, how many particles have failed and how far
from the origin (90th percentile and farthest), with the front speeds between the times at
which 1% and 95% of the failed particles had failed:

    gpdwarp run ucs --out runs/ucs-2ms           # the default scene, 2 m/s, omega 20
    .venv/bin/python docs/experiments/failure_front.py runs/ucs-2ms
"""

import sys
from pathlib import Path

import meshio
import numpy as np

run = Path(sys.argv[1])
frames = sorted((run / "frames").glob("frame_*.vtu"))
if not frames:
    sys.exit(f"failure_front: no frames in '{run / 'frames'}'")
mesh = meshio.read(frames[-1])
failed = np.asarray(mesh.point_data["damage_mode"]) != 0
t = np.asarray(mesh.point_data["damage_time"])[failed]
X = (mesh.points - mesh.point_data["displacement"])[failed]
order = np.argsort(t)
origin = X[order[:20]].mean(axis=0)
r = np.linalg.norm(X - origin, axis=1)
print(f"{failed.sum()} of {failed.size} particles failed, first at {t.min() * 1e6:.2f} us")
print("| t (us) | failed | r90 (mm) | farthest (mm) |\n|---|---|---|---|")
for tk in np.linspace(t.min(), t.max(), 12):
    s = t <= tk
    print(f"| {tk * 1e6:.2f} | {s.sum()} | {np.percentile(r[s], 90) * 1e3:.1f} | {r[s].max() * 1e3:.1f} |")
t1, t95 = t[order[int(0.01 * len(t))]], t[order[int(0.95 * len(t)) - 1]]
a, b = t <= t1, t <= t95
print(f"front speed between {t1 * 1e6:.2f} and {t95 * 1e6:.2f} us: r90 "
      f"{(np.percentile(r[b], 90) - np.percentile(r[a], 90)) / (t95 - t1):.0f} m/s, "
      f"farthest {(r[b].max() - r[a].max()) / (t95 - t1):.0f} m/s")
