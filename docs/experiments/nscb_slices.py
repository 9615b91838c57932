"""Mid-thickness slices of NSCB run directories at given times, damage drawn 0 (pale) to 1 (black) on the
deformed particles: one row per run, one column per time (the nearest frame).

    python docs/experiments/nscb_slices.py --times 35,60,80,100,120,142 --out FILE.png RUN_DIR [RUN_DIR ...]

Made for docs/fracture.md ("release_open"): the fault law's NSCB between bars with and without the release
of its open cracks, beside the particle law's.
"""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402


def frames(run: Path) -> list[tuple[float, Path]]:
    root = ET.parse(run / "frames.pvd").getroot()
    return [(float(e.get("timestep")), run / e.get("file")) for e in root.iter("DataSet")]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--times", required=True, help="comma-separated times [us]")
    ap.add_argument("--labels", default=None, help="comma-separated row labels (default: the run paths)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    times = [float(t) * 1e-6 for t in args.times.split(",")]
    labels = args.labels.split(",") if args.labels else [str(r) for r in args.runs]
    fig, axes = plt.subplots(len(args.runs), len(times), figsize=(2.6 * len(times), 1.75 * len(args.runs) + 0.3),
                             squeeze=False)
    for row, (run, label) in enumerate(zip(args.runs, labels)):
        available = frames(run)
        for col, t in enumerate(times):
            t_frame, path = min(available, key=lambda a: abs(a[0] - t))
            m = meshio.read(path)
            x = m.points + m.point_data["displacement"]
            mid = np.abs(m.points[:, 2] - np.median(m.points[:, 2])) < 0.6e-3
            ax = axes[row][col]
            ax.scatter(x[mid, 0] * 1e3, x[mid, 1] * 1e3, c=m.point_data["damage"][mid], s=0.8, cmap="inferno_r",
                       vmin=0.0, vmax=1.0)
            ax.set_aspect("equal")
            ax.axis("off")
            ax.set_title(f"{label}: {t_frame * 1e6:.0f} us", fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print("wrote", args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
