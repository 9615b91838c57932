"""The ucs peak against dx under the two Weibull draws for the pair law and the phase field (the

The pair law was retired on 2026-12-23 (docs/fracture.md, "The scorecard"): its cases here run from commit 7b80063.

particle law's rows are in `gpdwarp study convergence`, docs/speed-vs-error.md).

ucs at 2 m/s, omega 20, seed 1, dx 3, 2, 1.5, 1 mm, strength_scaling none and volume; two runs
at a time in separate processes. Prints a markdown table (and writes it with the raw rows to
OUT, default runs/strength-scaling). About 35 minutes on 2 cores.

    .venv/bin/python docs/experiments/strength_scaling.py [OUT]
"""

import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

RESOLUTIONS = (1.0e-3, 1.5e-3, 2.0e-3, 3.0e-3)
LAWS = ("pair", "phasefield")
SCALINGS = ("none", "volume")


def one(case):
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    law, scaling, dx = case
    params = {"dx": dx, "speed": 2.0, "omega": 20.0, "seed": 1, "damage_law": law}
    if scaling != "none":
        params["strength_scaling"] = scaling
    out = Run(UCS(params), None, quiet=True).execute()
    keys = ("peak_stress", "weibull_scale", "broken_pair_fraction", "fragments", "energy_balance_error_max",
            "wall_seconds", "particles")
    row = {"law": law, "scaling": scaling, "dx_mm": dx * 1e3, **{k: out.get(k) for k in keys}}
    print(json.dumps(row), flush=True)
    return row


def table(rows) -> str:
    lines = ["| law | draw | " + " | ".join(f"dx {d * 1e3:g} mm" for d in sorted(RESOLUTIONS, reverse=True)) +
             " | spread (max / min - 1) |", "|---|---|" + "---|" * len(RESOLUTIONS) + "---|"]
    for law in LAWS:
        for scaling in SCALINGS:
            by_dx = {r["dx_mm"]: r for r in rows if r["law"] == law and r["scaling"] == scaling}
            peaks = [by_dx[d * 1e3]["peak_stress"] / 1e6 for d in sorted(RESOLUTIONS, reverse=True) if d * 1e3 in by_dx]
            cells = [f"{by_dx[d * 1e3]['peak_stress'] / 1e6:.1f} MPa, {by_dx[d * 1e3]['broken_pair_fraction']:.1%}"
                     if d * 1e3 in by_dx else "-" for d in sorted(RESOLUTIONS, reverse=True)]
            spread = f"{max(peaks) / min(peaks) - 1.0:.1%}" if len(peaks) == len(RESOLUTIONS) else "-"
            lines.append(f"| {law} | {scaling} | " + " | ".join(cells) + f" | {spread} |")
    return "\n".join(lines) + "\n"


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/strength-scaling")
    out.mkdir(parents=True, exist_ok=True)
    # the costly cases first, so that the two workers finish together
    cases = [(law, scaling, dx) for dx in RESOLUTIONS for law in LAWS for scaling in SCALINGS]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as pool:
        rows = list(pool.map(one, cases))
    (out / "rows.json").write_text(json.dumps(rows, indent=1))
    text = table(rows)
    (out / "table.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
