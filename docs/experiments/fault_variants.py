"""The fault law on ucs with other options of the law, side by side (the issue "Faults that slide").

Each case is a set of the fault law's options (gpdwarp/core/laws/fault.py FaultLaw.options:
release_time [s] or release_crossings (in dx / c_R), plane_angle [deg here], friction, max_cracks (1, 2),
obscuration_speed [m/s] or obscuration (in c_0), release (linear, cohesive), mode_rule (tension,
griffith), cut_over_cracks (0, 1), discrete_bands (0, 1), shear_fracture_energy [J/m^2], the rock's G_II) and ucs parameters (speed, omega, dx, seed, ...);
the run is ucs under the fault law with them. Printed: the peak, the loss of capacity (time, the share at
damage >= 0.5, the paper-style pieces of >= 5% and 1% of the mass), the same at the end with the
separated pieces, the energy the damage and the friction took, the balance, and the wall time.

    python docs/experiments/fault_variants.py "release_crossings=3" "release_crossings=10" "release_crossings=30"
    python docs/experiments/fault_variants.py "plane_angle=15" "plane_angle=29.5" "plane_angle=45"
    python docs/experiments/fault_variants.py "obscuration=0.38" "obscuration=0.38 speed=20" --workers 2
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

LAW_KEYS = {"release_time", "release_crossings", "plane_angle", "friction", "obscuration_speed", "obscuration",
            "residual_strength", "shear_fracture_energy", "max_cracks"}
LAW_WORDS = {"release", "mode_rule"}
LAW_FLAGS = {"cut_over_cracks", "discrete_bands", "granular", "release_open"}


def parse(case: str) -> tuple[dict, dict]:
    law, scene = {}, {}
    for item in case.split():
        key, value = item.split("=", 1)
        if key in LAW_KEYS:
            law[key] = float(value)
        elif key in LAW_WORDS:
            law[key] = value
        elif key in LAW_FLAGS:
            law[key] = value.lower() in ("1", "true", "yes", "on")
        else:
            scene[key] = value
    return law, scene


def run_case(case: str, threads: int) -> dict:
    os.environ["GPDWARP_THREADS"] = str(threads)
    import warp as wp

    wp.config.quiet = True
    import gpdwarp  # noqa: F401
    from gpdwarp.core.material import Material
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    law, scene = parse(case)
    mat = Material()
    options = {}
    if "release_crossings" in law:
        dx = float(scene.get("dx", 2.0e-3))
        options["release_time"] = law["release_crossings"] * dx / mat.rayleigh_wave_speed
    if "release_time" in law:
        options["release_time"] = law["release_time"]
    if "plane_angle" in law:
        options["plane_angle"] = math.radians(law["plane_angle"])
    if "friction" in law:
        options["friction"] = law["friction"]
    if "residual_strength" in law:
        options["residual_strength"] = law["residual_strength"]
    if "obscuration" in law:
        options["obscuration_speed"] = law["obscuration"] * mat.bar_wave_speed
    if "obscuration_speed" in law:
        options["obscuration_speed"] = law["obscuration_speed"]
    if "max_cracks" in law:
        options["max_cracks"] = int(law["max_cracks"])
    for key in (LAW_WORDS | LAW_FLAGS) & set(law):
        options[key] = law[key]

    class Variant(UCS):
        def build(self, device):
            model, solver_options = super().build(device)
            if "shear_fracture_energy" in law:
                # the rock's G_II [J/m^2] (route (b)'s shear crack; Material: 1e3-1e4 in the literature)
                model.material = dataclasses.replace(model.material, shear_fracture_energy=law["shear_fracture_energy"])
            solver_options.update(options)
            return model, solver_options

    t0 = time.perf_counter()
    run = Run(Variant({"damage_law": "fault", **scene}), None, quiet=True)
    s = run.execute()
    hist = run.history
    # the most the prism carries after its loss of capacity (hardening, if above the peak before it)
    t_loss = s.get("capacity_loss_time")
    after = [r["compressive_stress"] for r in hist if t_loss is not None and r["time"] > t_loss]
    stages = np.bincount(run.solver.law.fault_stage.numpy(), minlength=3)
    return {"case": case, "s": s, "wall": time.perf_counter() - t0, "after_loss": max(after, default=None),
            "stages": f"{stages[1]} / {stages[2]}",
            "damage": hist[-1]["damage_dissipation"], "friction": hist[-1].get("friction_dissipation", 0.0)}


def fmt(r: dict) -> str:
    s = r["s"]

    def pct(x):
        return "-" if x is None else f"{100 * x:.0f}%"

    loss = (f"{s['capacity_loss_time'] * 1e6:.0f} us, {pct(s['cracked_share_at_loss'])}, "
            f"{s['pieces_paper_5pct_at_loss']} ({s['pieces_paper_1pct_at_loss']})"
            if s.get("capacity_loss_time") is not None else "not lost")
    after = "-" if r.get("after_loss") is None else f"{r['after_loss'] / 1e6:.1f}"
    return (f"| {r['case']} | {s['peak_stress'] / 1e6:.1f} | {loss} | {after} | {pct(s['cracked_share_at_end'])}, "
            f"{s['pieces_paper_5pct_at_end']} ({s['pieces_paper_1pct_at_end']}), separated "
            f"{s['pieces_separated_5pct_at_end']} ({s['pieces_separated_1pct_at_end']}) | {r['damage']:.1f} / "
            f"{r['friction']:.2f} | {r['stages']} | {100 * s['energy_balance_error_max']:+.2f}% | {r['wall']:.0f} s |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cases", nargs="+", help='"key=value key=value": the law\'s options and ucs parameters')
    ap.add_argument("--workers", type=int, default=1, help="cases at once (each on 2 // workers threads)")
    args = ap.parse_args(argv)
    threads = max(1, 2 // args.workers)
    print("| case | peak (MPa) | loss of capacity: time, d >= 0.5, pieces >= 5% (1%) | most after the loss (MPa) | end: d >= 0.5, pieces, "
          "separated | damage / friction (J) | second crack / granular (particles) | balance max | wall |")
    print("|---|---|---|---|---|---|---|---|---|")
    with ProcessPoolExecutor(args.workers) as pool:
        for r in pool.map(run_case, args.cases, [threads] * len(args.cases)):
            print(fmt(r), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
