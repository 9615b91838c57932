"""Does slower loading let a crack unload the prism before the rest fails? ucs at 1 /s and 6.67 /s.

The pair law was retired on 2026-12-23 (docs/fracture.md, "The scorecard"): its cases here run from commit 7b80063.

NOT part of the package (docs/experiments/README.md, "Measured: loading 33 times slower").

    python docs/experiments/slow_rate.py [RUNS]     # RUNS: a folder of run directories (default runs/slow-rate)

Runs `gpdwarp run ucs --set damage_law=LAW --set speed=V` (omega 20, seed 1, dx 2 mm, the scene's
own stop) for the cases below into RUNS/ucs-LAW-V, reusing a run directory whose summary.json says
"completed", two at a time (about 30 minutes on 2 cores). Prints a markdown
table from each run's history.csv and summary.json:

- the first failure and the peak (time and platen stress), and how long after the first failure
  the stress has fallen to half the peak (the collapse);
- the damaged share, broken pairs (bond-graph laws) and fragments at the end, the largest
  fragment's share, and the energy balance;
- the strain energy stored at the peak, and the energy the damage law has dissipated by the end,
  against what one tensile crack through the prism's 60 x 20 mm face and one shear plane through
  its 50 x 20 mm section at 45 degrees dissipate (G_I and G_II of gpdwarp/core/material.py);
- the load the platen adds while a crack running at the Rayleigh speed crosses the 50 mm width,
  E (v / H) (W / c_R), as a share of the peak: the estimate for "the load outruns the crack".

Then, for the paper's strain rates (Table 4), Grady's (1982) energy-limited fragment size of a
brittle solid, s = (sqrt(20) K_IC / (rho c_0 strain_rate))^(2/3), and the prism's volume over s^3,
beside the paper's fragment counts (arithmetic only).
"""

from __future__ import annotations

import csv
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

CASES = (("pair", 0.06), ("pair", 0.4), ("pair", 2.0), ("phasefield", 0.06), ("particle", 0.06))
WIDTH, HEIGHT, THICKNESS = 0.05, 0.06, 0.02


def run_dir(root: Path, law: str, speed: float) -> Path:
    return root / f"ucs-{law}-{speed:g}"


def one(case):
    law, speed, out = case
    out = Path(out)
    if (out / "summary.json").exists() and json.loads((out / "summary.json").read_text())["status"] == "completed":
        return str(out)
    import warp as wp

    wp.config.quiet = True
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    Run(UCS({"damage_law": law, "speed": speed}), out, quiet=True).execute()
    return str(out)


def row(law: str, speed: float, out: Path) -> dict:
    from gpdwarp.core.material import Material

    mat = Material()
    summary = json.loads((out / "summary.json").read_text())
    hist = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(out / "history.csv"))]
    stress = [r["compressive_stress"] for r in hist]
    i_peak = max(range(len(hist)), key=stress.__getitem__)
    peak = stress[i_peak]
    first = next((r for r in hist if r["damaged_fraction"] > 0.0), None)
    half = next((r for r in hist[i_peak:] if r["compressive_stress"] < 0.5 * peak), None)
    tensile_crack = mat.fracture_energy * HEIGHT * THICKNESS
    shear_plane = mat.shear_fracture_energy * WIDTH * THICKNESS * math.sqrt(2.0)
    rise = mat.youngs_modulus * speed / HEIGHT * WIDTH / mat.rayleigh_wave_speed
    return {
        "law": law, "speed": speed,
        "first_failure_time": first["time"] if first else None,
        "first_failure_stress": first["compressive_stress"] if first else None,
        "peak_time": hist[i_peak]["time"], "peak": peak,
        "collapse": (half["time"] - first["time"]) if (half and first) else None,
        "damaged": summary["damaged_fraction"], "broken_pairs": summary.get("broken_pair_fraction"),
        "fragments": summary["fragments"], "fragments_5pct": summary.get("fragments_by_min_size", {}).get("5pct_mass"),
        "largest": summary.get("largest_fragment_share"),
        "energy_balance": summary["energy_balance_error_max"],
        "stored_at_peak": hist[i_peak]["strain_energy"],
        "damage_dissipation_end": hist[-1]["damage_dissipation"],
        "one_tensile_crack": tensile_crack, "one_shear_plane": shear_plane,
        "load_rise_per_crossing": rise / peak,
        "wall_seconds": summary["wall_seconds"],
    }


def _f(x, fmt, none="-"):
    return none if x is None else format(x, fmt)


def table(rows) -> str:
    lines = ["| law | speed (m/s) | first failure: time (ms), stress (MPa) | peak: time (ms), stress (MPa) | "
             "first failure to half the peak (us) | damaged | pairs broken | fragments >= 10 particles / >= 5% mass, "
             "largest | energy balance | stored at the peak (J) | damage dissipation by the end (J) | "
             "load added while a crack crosses the width |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['law']} | {r['speed']:g} | {_f(r['first_failure_time'] and r['first_failure_time'] * 1e3, '.3f')}, "
            f"{_f(r['first_failure_stress'] and r['first_failure_stress'] / 1e6, '.1f')} | "
            f"{r['peak_time'] * 1e3:.3f}, {r['peak'] / 1e6:.1f} | {_f(r['collapse'] and r['collapse'] * 1e6, '.1f')} | "
            f"{r['damaged']:.1%} | {_f(r['broken_pairs'], '.1%')} | {r['fragments']} / {_f(r['fragments_5pct'], 'd')}, "
            f"{_f(r['largest'], '.1%')} | {r['energy_balance']:+.2%} | {r['stored_at_peak']:.2f} | "
            f"{r['damage_dissipation_end']:.2f} | "
            f"{r['load_rise_per_crossing']:.1%} of the peak |")
    r = rows[0]
    lines.append("")
    lines.append(f"One tensile crack through the 60 x 20 mm face dissipates G_I A = {r['one_tensile_crack']:.3f} J, one "
                 f"shear plane at 45 degrees through the 50 x 20 mm section G_II A = {r['one_shear_plane']:.2f} J.")
    return "\n".join(lines) + "\n"


PAPER_FRAGMENTS = ((1.0, 2), (33.33, 3), (133.3, 10), (166.7, 12), (333.3, 10), (500.0, 13), (666.7, 20))


def grady() -> str:
    from gpdwarp.core.material import Material

    mat = Material()
    volume = WIDTH * HEIGHT * THICKNESS
    lines = ["| strain rate (1/s) | Grady's s (mm) | prism volume / s^3 | paper's fragments |", "|---|---|---|---|"]
    for rate, paper in PAPER_FRAGMENTS:
        s = (math.sqrt(20.0) * mat.fracture_toughness / (mat.density * mat.bar_wave_speed * rate)) ** (2.0 / 3.0)
        lines.append(f"| {rate:g} | {s * 1e3:.1f} | {volume / s**3:.2g} | {paper} |")
    return "\n".join(lines) + "\n"


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/slow-rate")
    root.mkdir(parents=True, exist_ok=True)
    cases = [(law, speed, str(run_dir(root, law, speed))) for law, speed in CASES]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as pool:
        list(pool.map(one, cases))
    rows = [row(law, speed, run_dir(root, law, speed)) for law, speed in CASES]
    (root / "rows.json").write_text(json.dumps(rows, indent=1))
    text = table(rows) + "\n" + grady()
    (root / "table.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
