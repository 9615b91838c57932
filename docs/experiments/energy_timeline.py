"""Where the energy went in a fracture run: its history as a table, around the peak and the loss of capacity.

For a run directory (any scene with a `compressive_stress` or `support_force` column, any damage law),
prints every k-th record from the first failure to the end: time, load, the share of particles past
onset and at damage >= 0.5 (the paper's crack), and the energy terms [J]: stored (strain), kinetic,
damage dissipation, friction work (laws that book it), viscous and hourglass dissipation, the work of
the platens, and the balance. Then the same terms at the peak and at the loss of capacity.

    python docs/experiments/energy_timeline.py RUN_DIR [--every 10]
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

COLUMNS = (("time", 1e6, "t [us]"), ("load", 1e-6, "load [MPa]"), ("damaged_fraction", 100, "onset %"),
           ("cracked_fraction", 100, "d>=0.5 %"), ("strain_energy", 1, "stored"), ("kinetic_energy", 1, "kinetic"),
           ("damage_dissipation", 1, "damage"), ("friction_dissipation", 1, "friction"),
           ("viscous_dissipation", 1, "viscous"), ("hourglass_dissipation", 1, "hourglass"),
           ("external_work", 1, "platen work"), ("energy_balance_error", 100, "balance %"))


def rows_of(run_dir: Path) -> list[dict]:
    with open(run_dir / "history.csv", newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    for r in rows:
        r["load"] = r.get("compressive_stress", r.get("support_force", 0.0))
    return rows


def line(r: dict) -> str:
    return " | ".join(f"{r[k] * s:.3g}" if k in r else "-" for k, s, _ in COLUMNS)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--every", type=int, default=10, help="print every k-th record after the first failure")
    args = ap.parse_args(argv)
    rows = rows_of(args.run_dir)
    summary = json.loads((args.run_dir / "summary.json").read_text())
    print("| " + " | ".join(label for _, _, label in COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))
    first = next((k for k, r in enumerate(rows) if r["damaged_fraction"] > 0), len(rows) - 1)
    for k in range(max(first - 1, 0), len(rows), args.every):
        print(f"| {line(rows[k])} |")
    peak = max(rows, key=lambda r: r["load"])
    print(f"\npeak:  | {line(peak)} |")
    t_loss = summary.get("capacity_loss_time")
    if t_loss is not None:
        loss = min(rows, key=lambda r: abs(r["time"] - t_loss))
        print(f"loss:  | {line(loss)} |")
    print(f"end:   | {line(rows[-1])} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
